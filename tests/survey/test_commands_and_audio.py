"""The import command, the committed demo crowd and the audio duration reader."""

import importlib.util
import io
from pathlib import Path

import pandas as pd
import pytest
from django.core.management import call_command
from django.core.management.base import CommandError

from studies.audio import AudioError, stored_audio_duration
from studies.audio import audio_duration as recording_duration
from survey.demo import DEMO_RESPONSES
from survey.models import Cell, Participant
from survey.services.cells import cells_sync
from tests.factories import MonologueFactory, StudyFactory
from tests.media import m4a_silence, mp3_silence, wav_silence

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
        f"{source}:3: prefix 7 out of range 1..4 for monologue 'm1'",
        f"{source}:3: q1 names unknown object 'ufo'",
        f"{source}:3: attention_passed 'x' is not true/false/1/0",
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
    assert recording_duration(path.read_bytes(), path.name) == pytest.approx(2.81, abs=0.01)


@pytest.mark.parametrize(
    ("name", "data", "seconds"),
    [
        ("u.mp3", mp3_silence(3.0), 3.0),
        ("u.m4a", m4a_silence(2.0), 2.0),
        ("u.wav", wav_silence(1.5), 1.5),
    ],
)
def test_durations_of_every_accepted_format(name, data, seconds):
    """The media library reads the duration of tiny real MP3, M4A and WAV files (Chromium plays them)."""
    assert recording_duration(data, name) == pytest.approx(seconds, abs=0.01)


@pytest.mark.parametrize(
    ("name", "data", "message"),
    [
        ("u.ogg", b"not an ogg file", "the file's content is not Ogg audio"),
        ("u.wav", b"RIFF junk", "the file's content is not WAV audio"),
        ("u.wav", b"RIFF\0\0\0\0WAVEjunk", "the duration of this WAV file cannot be read"),
        ("u.mp3", b"ID3", "the duration of this MP3 file cannot be read"),
        ("u.m4a", mp3_silence(1.0), "the file's content is MP3 audio, not MP4"),
        ("u.webm", b"\x1aE\xdf\xa3", "the duration of this WEBM file cannot be read"),
    ],
)
def test_unreadable_audio_is_refused(name, data, message):
    with pytest.raises(AudioError, match=f"^{name}: {message}"):
        recording_duration(data, name)


@pytest.mark.django_db
def test_cells_count_the_seconds_of_mp3_and_m4a(settings):
    """The "listened to the end" check gets real durations for formats beyond Ogg and WAV."""
    from django.core.files.base import ContentFile

    from studies.models import Utterance

    monologue = MonologueFactory(study=StudyFactory())
    for order, (name, data) in enumerate(
        [("a.mp3", mp3_silence(3.0)), ("b.m4a", m4a_silence(2.0))], start=1
    ):
        Utterance.objects.create(
            monologue=monologue, order=order, text=f"U{order}", audio=ContentFile(data, name=name)
        )
    cells_sync(study=monologue.study)
    seconds = sorted(
        Cell.objects.filter(study=monologue.study).values_list("prefix", "audio_seconds")
    )
    assert seconds[0] == (1, pytest.approx(3.0, abs=0.01))
    assert seconds[-1] == (2, pytest.approx(5.0, abs=0.01))
    assert stored_audio_duration(Utterance.objects.get(order=2).audio) == pytest.approx(
        2.0, abs=0.01
    )
