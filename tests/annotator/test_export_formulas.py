"""Formula injection: annotations.csv and linguistic.csv neutralise text cells, keep numbers."""

import csv
import io

import pytest
from django.core.management import call_command

from annotator import exports, services
from modeling.engine.io import read_linguistic
from studies.models import Monologue, SceneObject, Utterance
from tests.factories import AnnotatorFactory

pytestmark = pytest.mark.django_db

TEXT = "=cmd|' /C calc'!A0 and the tube"


@pytest.fixture
def hostile(small_study):
    """The small study with a span, an annotator and ids that a spreadsheet would run."""
    s = small_study
    Utterance.objects.filter(pk=s["u1"].pk).update(text=TEXT)
    s["u1"].refresh_from_db()
    user = AnnotatorFactory(username="@evil")
    services.mention_create(
        annotator=user,
        utterance=s["u1"],
        start=0,
        end=18,
        text=TEXT[:18],
        object_ids=[s["tube"].id, s["box"].id],
        is_topic=True,
    )
    services.submission_submit(annotator=user, monologue=s["monologue"])
    # Ids a bundle cannot give today, written into the rows directly: the writer must not trust them.
    Monologue.objects.filter(pk=s["monologue"].pk).update(slug="-m1")
    SceneObject.objects.filter(pk=s["tube"].pk).update(slug="+tube")
    return s


def test_annotations_csv_neutralises_spans_and_names(hostile):
    out = io.StringIO(newline="")
    assert exports.write_annotations_csv(study=hostile["study"], out=out) == 1
    (row,) = csv.DictReader(io.StringIO(out.getvalue(), newline=""))
    assert row["text"] == "'" + TEXT[:18]
    assert row["annotator"] == "'@evil"
    assert row["monologue"] == "'-m1"
    assert row["objects"] == "'+tube;box"
    assert (row["utterance"], row["start"], row["end"], row["topic"]) == ("1", "0", "18", "true")


def test_linguistic_csv_neutralises_ids_and_reads_back(hostile, tmp_path):
    call_command("export_annotations", "small", str(tmp_path), stdout=io.StringIO())
    rows = list(csv.DictReader((tmp_path / "linguistic.csv").open(newline="")))
    assert {r["monologue"] for r in rows} == {"'-m1"}
    assert {r["object"] for r in rows} == {"'+tube", "box"}
    assert {r["N"] for r in rows} <= {"0.0", "1.0"}  # numbers stay numbers (the engine writer)
    frame = read_linguistic(tmp_path / "linguistic.csv")
    assert set(frame["monologue"]) == {"-m1"} and set(frame["object"]) == {"+tube", "box"}
    annotations = list(csv.DictReader((tmp_path / "annotations.csv").open(newline="")))
    assert annotations[0]["text"] == "'" + TEXT[:18]
