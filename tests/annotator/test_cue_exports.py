"""cues.csv and cue_intervals.csv: complete, from the counting cue annotators, neutralised."""

import io

import pytest
from django.core.management import call_command
from django.test import Client

from annotator import cues, exports, services
from annotator.models import AnnotationSettings, Cue, CueSource
from annotator.readiness import annotation_findings
from modeling.engine.cues import CUES_COLUMNS
from studies.memberships import study_owner_give
from tests.factories import AnnotatorFactory, ResearcherFactory

pytestmark = pytest.mark.django_db


@pytest.fixture
def marked(cue_study):
    """Return cue_study with a submitted gesture, an unsubmitted gaze and an imported gaze."""
    done, busy = AnnotatorFactory(username="done"), AnnotatorFactory(username="busy")
    monologue = cue_study["monologue"]
    for annotator, kind, obj, start, end in [
        (done, "gesture", "tube", 0.5, 1.0),
        (busy, "gaze", "box", 0.5, 1.0),
    ]:
        cues.cue_create(
            annotator=annotator,
            monologue=monologue,
            kind_id=cue_study["kinds"][kind].id,
            object_id=cue_study[obj].id,
            start=start,
            end=end,
        )
    services.submission_submit(annotator=done, monologue=monologue)
    imported = CueSource.objects.create(monologue=monologue, imported_name="=take.eaf")
    Cue.objects.create(
        source=imported,
        kind=cue_study["kinds"]["gaze"],
        scene_object=cue_study["box"],
        start_seconds=2.9,
        end_seconds=3.1,
    )
    return {**cue_study, "imported": imported}


def test_cues_csv_is_complete_and_counts_the_submitted_and_the_imported(marked):
    out = io.StringIO()
    assert exports.write_cues_csv(study=marked["study"], out=out) == 4
    # Two cue annotators: "done" gestured at the tube in step 1, the import gazed at the box in
    # step 2; "busy" has not submitted and does not count.
    assert out.getvalue().splitlines() == [
        ",".join(CUES_COLUMNS),
        "m1,1,tube,0.5,0.0,0.5",
        "m1,1,box,1.0,0.0,0.0",
        "m1,2,tube,1.0,0.0,0.0",
        "m1,2,box,0.5,0.5,0.0",
    ]


def test_the_raw_intervals_name_their_source_and_neutralise_formulas(marked):
    out = io.StringIO()
    assert exports.write_cue_intervals_csv(study=marked["study"], out=out) == 2
    assert out.getvalue().splitlines() == [
        "monologue,source,kind,counts_as,object,start,end",
        "m1,done,gesture,gesture,tube,0.5,1.0",
        f"m1,'=take.eaf#{marked['imported'].pk},gaze,gaze,box,2.9,3.1",
    ]


def test_the_downloads_and_the_command_write_both_files(marked, tmp_path):
    researcher = ResearcherFactory()
    study_owner_give(study=marked["study"], owner=researcher)
    client = Client()
    client.force_login(researcher)
    response = client.get("/annotate/small/export/cues.csv")
    assert response.status_code == 200
    assert response["Content-Disposition"].endswith('small-cues.csv"')
    assert response.content.decode().startswith("monologue,utterance,object,none,gaze,gesture")
    response = client.get("/annotate/small/export/cue_intervals.csv")
    assert b"m1,done,gesture" in response.content
    call_command("export_annotations", "small", str(tmp_path), stdout=io.StringIO())
    assert (tmp_path / "cues.csv").read_text().count("\n") == 5
    assert (tmp_path / "cue_intervals.csv").read_text().count("\n") == 3


def test_readiness_asks_for_word_timing_when_annotators_mark_cues(cue_study, small_study):
    study = cue_study["study"]
    assert annotation_findings(study) == []
    cue_study["u2"].words.update(start_seconds=None, end_seconds=None)
    findings = annotation_findings(study)
    title = cue_study["monologue"].title
    assert [f.message for f in findings] == [
        f"Annotators mark cues, and monologue “{title}” has no recording with word timing "
        "to mark them on: add its recording and align it."
    ]
    assert findings[0].level == "error"
    AnnotationSettings.objects.filter(study=study).update(layers="mentions")
    study.refresh_from_db()
    assert annotation_findings(study) == []
