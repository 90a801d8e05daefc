"""Each engine file format has one reader and one writer: every import and export agrees."""

import subprocess
import sys
from io import StringIO
from pathlib import Path

import pytest
from django.core.management import CommandError, call_command
from django.test import Client

from survey.models import Participant

ROOT = Path(__file__).resolve().parents[2]


def _run(*args) -> str:
    out = StringIO()
    call_command(*args, stdout=out)
    return out.getvalue()


@pytest.mark.django_db
@pytest.mark.parametrize("source", ["mean", "gold"])
def test_the_agreement_page_writes_linguistic_csv_as_export_engine_data(
    seeded_demo, researcher, tmp_path, source
):
    """The annotators' means (thirds, with three annotators) come out in the same bytes."""
    client = Client()
    client.force_login(researcher)
    page = client.get(f"/annotate/{seeded_demo.slug}/export/linguistic.csv?source={source}")
    _run("export_engine_data", seeded_demo.slug, str(tmp_path), "--source", source)
    assert page.content == (tmp_path / "linguistic.csv").read_bytes()
    assert b"0.3333333333333333" in page.content  # full precision, not "%.10g"


@pytest.mark.django_db
def test_the_survey_export_writes_responses_csv_as_export_engine_data(
    seeded_demo, researcher, tmp_path
):
    client = Client()
    client.force_login(researcher)
    page = client.get(f"/survey/{seeded_demo.slug}/export/responses/")
    _run("export_engine_data", seeded_demo.slug, str(tmp_path))
    assert page.content == (tmp_path / "responses.csv").read_bytes()


BAD_RESPONSES = (
    "participant,monologue,prefix,q1,q2,attention_passed\n"
    "p1,m1,2,o1,o2,true\n"
    "p1,m1,2,o1,,true\n"
    "p3,m9,2,o1,,true\n"
    "p4,m1,9,,,false\n"
    "p5,m1,x,o1,,1\n"
    "p6,m2,1,ghost,o3;o3,maybe\n"
    ",m2,1,,,no\n"
)


@pytest.mark.django_db
def test_a_faulty_responses_csv_reads_the_same_in_every_import(
    imported_study, engine_csvs, tmp_path
):
    """The engine's command line, survey_import and import_engine_data give the same lines."""
    bad = tmp_path / "responses.csv"
    bad.write_text(BAD_RESPONSES)
    cli = subprocess.run(
        [
            sys.executable, "-m", "modeling.engine", "evaluate",
            "--linguistic", str(engine_csvs[0]), "--responses", str(bad),
            "--out", str(tmp_path / "out"),
        ],
        cwd=ROOT, capture_output=True, text=True,
    )  # fmt: skip
    assert cli.returncode == 2
    expected = [line for line in cli.stderr.splitlines() if line.startswith(f"{bad}:")]
    assert len(expected) == 8, cli.stderr
    before = Participant.objects.count()
    with pytest.raises(CommandError) as survey:
        call_command("survey_import", imported_study.slug, str(bad))
    assert str(survey.value).splitlines()[1:] == expected
    files = ["--linguistic", str(engine_csvs[0]), "--responses", str(bad)]
    with pytest.raises(CommandError) as engine:
        _run("import_engine_data", imported_study.slug, *files)
    assert str(engine.value).splitlines() == expected
    assert Participant.objects.count() == before
