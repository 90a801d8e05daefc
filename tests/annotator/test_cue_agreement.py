"""Agreement on cues on the agreement page: kappas, overlap, disagreements and decisions."""

import io
import json

import pandas as pd
import pytest
from django.core.exceptions import ValidationError
from django.core.management import call_command
from django.urls import reverse

from annotator import cue_agreement
from annotator.cue_adjudications import cue_adjudication_set
from annotator.cues import cue_kinds_ensure
from annotator.models import AnnotationSettings, Cue, CueAdjudication, CueSource, Submission
from tests.factories import AnnotatorFactory, ResearcherFactory, SceneObjectFactory, StudyFactory
from tests.studies.timed import timed_recording

pytestmark = pytest.mark.django_db


@pytest.fixture
def two_sources(small_study):
    """Return small_study with an annotator's submitted cues and an imported tier set.

    Steps in seconds: step 1 is [0, 2.55), step 2 [2.55, 3.6) (tests/studies/timed.py).
    The annotator marks a gesture at the tube in step 1 and a gaze at the box in step 2; the
    import a gaze at the tube in step 1 and a longer gaze at the box in step 2.
    """
    study = small_study["study"]
    AnnotationSettings.objects.create(study=study, layers="both")
    monologue = small_study["monologue"]
    timed_recording(monologue)
    kinds = {k.name: k for k in cue_kinds_ensure(study=study)}
    annotator = AnnotatorFactory(username="ann")
    Submission.objects.create(
        annotator=annotator,
        monologue=monologue,
        state="submitted",
        submitted_at="2026-01-01T00:00Z",
    )
    mine = CueSource.objects.create(monologue=monologue, annotator=annotator)
    imported = CueSource.objects.create(monologue=monologue, imported_name="take.eaf")
    tube, box = small_study["tube"], small_study["box"]
    for source, kind, obj, start, end in [
        (mine, "gesture", tube, 0.5, 1.0),
        (mine, "gaze", box, 2.9, 3.3),
        (imported, "gaze", tube, 0.7, 1.2),
        (imported, "gaze", box, 2.8, 3.4),
    ]:
        Cue.objects.create(
            source=source, kind=kinds[kind], scene_object=obj, start_seconds=start, end_seconds=end
        )
    return {**small_study, "annotator": annotator, "imported": imported, "kinds": kinds}


def test_the_summary_has_the_kappas_and_the_overlap_of_a_hand_computation(two_sources):
    summary = cue_agreement.cue_agreement_summary(study=two_sources["study"])
    assert summary["available"]
    # The four items of tests/modeling/engine/test_cue_agreement.py: Fleiss 11/19, Cohen 3/5.
    assert summary["fleiss_kappa"] == pytest.approx(11 / 19)
    (pair,) = summary["pairwise_cohen"]
    assert (pair["a"], pair["b"], pair["kappa"]) == (
        "ann",
        f"take.eaf#{two_sources['imported'].pk}",
        pytest.approx(0.6),
    )
    (overlap,) = summary["overlap"]
    # The gazes at the box: 0.4 s shared of 0.6 s together.
    assert overlap["matched"] == 1 and overlap["mean_iou"] == pytest.approx(2 / 3)
    assert (overlap["unmatched_a"], overlap["unmatched_b"]) == (1, 1)
    per_kind = {row["kind"]: row["fleiss_kappa"] for row in summary["per_kind"]}
    # gaze: present (ann, import) at (1,tube) no/yes, (2,box) yes/yes; shares 3/8 present,
    # P_e = 34/64, P-bar = 3/4: kappa = 7/15. gesture: one present of eight, P-bar 3/4,
    # P_e = (1 + 49)/64: kappa = (48/64 - 50/64) / (14/64) = -1/7.
    assert per_kind["gaze"] == pytest.approx(7 / 15)
    assert per_kind["gesture"] == pytest.approx(-1 / 7)


def test_an_unsubmitted_annotators_cues_do_not_count(two_sources):
    Submission.objects.update(state="in_progress")
    summary = cue_agreement.cue_agreement_summary(study=two_sources["study"])
    assert not summary["available"]
    assert "two cue sources" in summary["reason"]


def test_the_disagreements_list_each_sources_status_and_intervals(two_sources):
    items = cue_agreement.cue_disagreements(study=two_sources["study"])
    assert [(i["monologue"], i["step"], i["object"]) for i in items] == [("m1", 1, "tube")]
    (item,) = items
    columns = {c["annotator"]: (c["status"], c["marks"]) for c in item["columns"]}
    assert columns["ann"] == ("gesture", ["gesture 0.50\u20131.00 s"])
    assert item["majority"] == "" and item["decision"] == ""


def test_a_decision_is_kept_with_its_history_and_turns_cues_csv_one_hot(two_sources):
    study, monologue, tube = two_sources["study"], two_sources["monologue"], two_sources["tube"]
    user = ResearcherFactory()
    cue_adjudication_set(monologue=monologue, step=1, scene_object=tube, status="gaze", user=user)
    cue_adjudication_set(
        monologue=monologue, step=1, scene_object=tube, status="gesture", user=user
    )
    assert cue_agreement.cue_adjudications(study=study) == {("m1", 1, "tube"): "gesture"}
    assert CueAdjudication.objects.filter(is_current=False).count() == 1
    rows = [("m1", 1, "tube", 0.0, 0.5, 0.5), ("m1", 1, "box", 1.0, 0.0, 0.0)]
    decided = cue_agreement.cue_rows_decided(rows, cue_agreement.cue_adjudications(study=study))
    assert decided == [("m1", 1, "tube", 0.0, 0.0, 1.0), ("m1", 1, "box", 1.0, 0.0, 0.0)]
    cue_adjudication_set(monologue=monologue, step=1, scene_object=tube, status="", user=user)
    assert cue_agreement.cue_adjudications(study=study) == {}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"status": "point"}, "Unknown cue status 'point'; use none, gaze, gesture."),
        ({"step": 3}, "has steps 1 to 2, not 3."),
        ({"step": 0}, "has steps 1 to 2, not 0."),
    ],
)
def test_a_bad_decision_is_refused_and_stores_nothing(two_sources, change, message):
    arguments = {
        "monologue": two_sources["monologue"],
        "step": 1,
        "scene_object": two_sources["tube"],
        "status": "gaze",
        "user": None,
        **change,
    }
    with pytest.raises(ValidationError) as error:
        cue_adjudication_set(**arguments)
    assert message in error.value.messages[0]
    assert not CueAdjudication.objects.exists()


def test_an_object_of_another_study_is_refused(two_sources):
    cup = SceneObjectFactory(study=StudyFactory(slug="other"), slug="cup")
    with pytest.raises(ValidationError, match="different studies"):
        cue_adjudication_set(
            monologue=two_sources["monologue"], step=1, scene_object=cup, status="gaze", user=None
        )


def test_the_agreement_page_shows_the_cue_section_and_takes_a_decision(two_sources, rclient):
    url = reverse("annotator:agreement", args=["small"])
    page = rclient.get(url)
    html = page.content.decode()
    assert 'id="cue-kappa-overall">0.579<' in html
    assert 'data-cue-item="m1-1-tube"' in html
    response = rclient.post(
        reverse("annotator:cue-adjudicate", args=["small"]),
        {"monologue": "m1", "step": "1", "object": "tube", "status": "gaze"},
    )
    assert response.status_code == 302 and response["Location"].endswith("#cue-agreement")
    assert CueAdjudication.objects.get().status == "gaze"


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"monologue": "m9", "step": "1", "object": "tube", "status": "gaze"}, "No such monologue"),
        ({"monologue": "m1", "step": "1", "object": "cup", "status": "gaze"}, "No such object"),
        ({"monologue": "m1", "step": "x", "object": "tube", "status": "gaze"}, "whole number"),
        ({"monologue": "m1", "step": "1", "object": "tube", "status": "T"}, "valid choice"),
        ({"monologue": "m1", "step": "7", "object": "tube", "status": "gaze"}, "not 7"),
    ],
)
def test_a_bad_decision_from_the_page_is_refused_with_its_message(
    two_sources, rclient, data, message
):
    response = rclient.post(reverse("annotator:cue-adjudicate", args=["small"]), data, follow=True)
    assert message in response.content.decode()
    assert not CueAdjudication.objects.exists()


def test_an_annotator_cannot_decide(two_sources, client):
    client.force_login(two_sources["annotator"])
    response = client.post(
        reverse("annotator:cue-adjudicate", args=["small"]),
        {"monologue": "m1", "step": "1", "object": "tube", "status": "gaze"},
    )
    assert response.status_code == 403
    assert not CueAdjudication.objects.exists()


def test_agreement_json_holds_the_cue_agreement(two_sources, rclient):
    response = rclient.get(reverse("annotator:export-agreement", args=["small"]))
    cues = json.loads(response.content)["cues"]
    assert cues["fleiss_kappa"] == pytest.approx(11 / 19)
    assert cues["overlap"][0]["mean_iou"] == pytest.approx(2 / 3)


def test_cues_csv_with_decisions_has_the_decided_item_one_hot(two_sources, rclient, tmp_path):
    cue_adjudication_set(
        monologue=two_sources["monologue"],
        step=1,
        scene_object=two_sources["tube"],
        status="gesture",
        user=None,
    )
    url = reverse("annotator:export-cues", args=["small"])
    mean = rclient.get(url)
    gold = rclient.get(url, {"source": "gold"})
    assert gold["Content-Disposition"].endswith('small-cues-gold.csv"')

    def tube_step_1(content: str) -> list[float]:
        table = pd.read_csv(io.StringIO(content))
        row = table[(table.utterance == 1) & (table.object == "tube")]
        return row[["none", "gaze", "gesture"]].to_numpy().tolist()[0]

    # The annotator's gesture and the import's gaze: half each; decided, gesture alone.
    assert tube_step_1(mean.content.decode()) == [0.0, 0.5, 0.5]
    assert tube_step_1(gold.content.decode()) == [0.0, 0.0, 1.0]
    call_command("export_annotations", "small", str(tmp_path), stdout=io.StringIO())
    assert tube_step_1((tmp_path / "cues.csv").read_text()) == [0.0, 0.0, 1.0]
