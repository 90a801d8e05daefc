"""The import command, the committed demo crowd and the audio duration reader."""

import importlib.util
import io
import wave
from pathlib import Path

import pandas as pd
import pytest
from django.core.management import call_command
from django.core.management.base import CommandError

from survey.audio import ogg_duration, wav_duration
from survey.demo import DEMO_RESPONSES
from survey.models import Participant

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.django_db
def test_import_command_round_trips_an_export(demo_study, tmp_path):
    source = tmp_path / "in.csv"
    source.write_text(
        "participant,monologue,prefix,q1,q2,attention_passed\n"
        "r1,m2,3,box,box;teacher,true\nr2,m3,1,,,false\n"
    )
    out = io.StringIO()
    call_command("survey_import", demo_study.slug, str(source), stdout=out)
    assert "Imported 2 participants" in out.getvalue()
    exported = tmp_path / "out.csv"
    call_command(
        "survey_export", demo_study.slug, "responses", "--out", str(exported), stderr=io.StringIO()
    )
    assert exported.read_text() == source.read_text()


@pytest.mark.django_db
def test_import_command_reports_every_problem_and_writes_nothing(demo_study, tmp_path):
    source = tmp_path / "bad.csv"
    source.write_text(
        "participant,monologue,prefix,q1,q2,attention_passed\nr1,m9,1,box,box,true\nr1,m1,7,ufo,,x\n"
    )
    with pytest.raises(CommandError) as error:
        call_command("survey_import", demo_study.slug, str(source))
    message = str(error.value)
    for fault in [
        f"{source}:2: unknown monologue 'm9'",
        f"{source}:3: duplicate participant 'r1'",
        f"{source}:3: prefix 7 is out of range 1..4",
        f"{source}:3: unknown object 'ufo'",
        f"{source}:3: attention_passed",
    ]:
        assert fault in message
    assert Participant.objects.count() == 0
    with pytest.raises(CommandError, match=r"missing\.csv:1: no such file"):
        call_command("survey_import", demo_study.slug, str(tmp_path / "missing.csv"))


def test_committed_demo_crowd_is_what_the_script_draws():
    spec = importlib.util.spec_from_file_location(
        "make_demo_responses", ROOT / "scripts" / "make_demo_responses.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    crowd, seed = module.demo_crowd()
    assert seed == 2023  # the seed the committed file was drawn with
    committed = pd.read_csv(DEMO_RESPONSES, keep_default_na=False)
    assert len(committed) == 160 and (committed["attention_passed"] == False).sum() == 2  # noqa: E712
    crowd["attention_passed"] = crowd["attention_passed"].map({True: "true", False: "false"})
    committed["attention_passed"] = committed["attention_passed"].map(
        {True: "true", False: "false"}
    )
    pd.testing.assert_frame_equal(crowd.reset_index(drop=True), committed, check_dtype=False)


def test_ogg_duration_of_the_demo_audio():
    path = ROOT / "studies" / "demo" / "ofai-tube" / "media" / "audio" / "m1-1.ogg"
    with path.open("rb") as stream:
        assert ogg_duration(stream) == pytest.approx(2.81, abs=0.01)


def test_wav_duration_and_unreadable_files():
    buffer = io.BytesIO()
    with wave.open(buffer, "wb") as wav:
        wav.setnchannels(1)
        wav.setsampwidth(2)
        wav.setframerate(8000)
        wav.writeframes(b"\0\0" * 12000)
    buffer.seek(0)
    assert wav_duration(buffer) == pytest.approx(1.5)
    assert ogg_duration(io.BytesIO(b"not an ogg file")) is None
    assert wav_duration(io.BytesIO(b"RIFF junk")) is None
