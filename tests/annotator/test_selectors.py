"""p_L, labels and kappa from known annotations; gold replacing the mean; the exports."""

import csv
import io
import json

import numpy as np
import pandas as pd
import pytest
from django.core.management import call_command
from statsmodels.stats.inter_rater import aggregate_raters, cohens_kappa, fleiss_kappa

from annotator import exports, presenters, selectors, services
from modeling.engine.inputs import validate_linguistic
from studies.models import Study
from tests.factories import AnnotatorFactory


def annotate(user, s, spans, submit=True):
    """Create (start, end, objects, topic) spans in u1 for user and submit the monologue."""
    for start, end, objects, topic in spans:
        services.mention_create(
            annotator=user,
            utterance=s["u1"],
            start=start,
            end=end,
            text=s["u1"].text[start:end],
            object_ids=[s[o].id for o in objects],
            is_topic=topic,
        )
    if submit:
        services.submission_submit(annotator=user, monologue=s["monologue"])


@pytest.fixture
def three(small_study):
    """Three annotators of "Take the tube and put it in the box." (u2 left unannotated)."""
    a, b, c = (AnnotatorFactory(username=f"ann-{x}") for x in "abc")
    s = small_study
    # a: tube topic, box mentioned. b: tube and box both topic. c: only "it" as tube, topic.
    annotate(a, s, [(5, 13, ["tube"], True), (28, 35, ["box"], False)])
    annotate(b, s, [(5, 13, ["tube"], True), (28, 35, ["box"], True)])
    annotate(c, s, [(22, 24, ["tube"], True)])
    return s


def row(table, utterance, obj):
    found = table[(table.utterance == utterance) & (table.object == obj)]
    return found[["N", "M", "T"]].to_numpy()[0].tolist()


def test_linguistic_table_is_the_mean_of_each_annotators_distribution(three):
    table = selectors.linguistic_table(study=three["study"])
    assert list(table.columns) == ["monologue", "utterance", "object", "N", "M", "T"]
    assert len(table) == 2 * 2  # two utterances x two objects, complete
    # tube in u1: a T=1, b T=1/2 (two topics), c T=1 -> mean T 5/6, M 1/6.
    assert row(table, 1, "tube") == pytest.approx([0, 1 / 6, 5 / 6])
    # box in u1: a M, b T=1/2, c N -> N 1/3, M 1/2, T 1/6.
    assert row(table, 1, "box") == pytest.approx([1 / 3, 1 / 2, 1 / 6])
    assert row(table, 2, "box") == [1.0, 0.0, 0.0]
    assert validate_linguistic(table) == []


def test_unsubmitted_work_is_left_out(small_study):
    annotate(AnnotatorFactory(), small_study, [(5, 13, ["tube"], True)], submit=False)
    assert selectors.linguistic_table(study=small_study["study"]).empty
    assert selectors.mention_rows(study=small_study["study"]).empty


def test_gold_replaces_the_mean_and_adjudication_changes_p_l(three, researcher):
    study = three["study"]
    services.adjudication_set(
        utterance=three["u1"], scene_object=three["box"], status="T", user=researcher
    )
    assert row(selectors.linguistic_table(study=study, source="gold"), 1, "box") == [0, 0, 1]
    assert row(selectors.linguistic_table(study=study, source="mean"), 1, "box") == pytest.approx(
        [1 / 3, 1 / 2, 1 / 6]
    )
    services.adjudication_set(
        utterance=three["u1"], scene_object=three["box"], status="", user=researcher
    )
    assert row(selectors.linguistic_table(study=study, source="gold"), 1, "box") == pytest.approx(
        [1 / 3, 1 / 2, 1 / 6]
    )


def test_gold_import_covering_an_unannotated_study_gives_a_complete_table(small_study):
    rows = [
        ("m1", u, o, "T" if (u, o) == (1, "tube") else "N") for u in (1, 2) for o in ("tube", "box")
    ]
    services.gold_import(study=small_study["study"], rows=rows)
    table = selectors.linguistic_table(study=small_study["study"], source="gold")
    assert len(table) == 4 and row(table, 1, "tube") == [0, 0, 1]
    assert selectors.linguistic_table(study=small_study["study"], source="mean").empty


def test_labels_majority_and_accept_majority(three, researcher):
    items = {
        (i["utterance"], i["object"]): i for i in selectors.agreement_items(study=three["study"])
    }
    assert items[(1, "tube")]["labels"] == {"ann-a": "T", "ann-b": "T", "ann-c": "T"}
    assert items[(1, "tube")]["unanimous"]
    assert items[(1, "box")]["labels"] == {"ann-a": "M", "ann-b": "T", "ann-c": "N"}
    assert items[(1, "box")]["majority"] == ""
    assert services.adjudication_accept_majority(study=three["study"], user=researcher) == 3
    items = {
        (i["utterance"], i["object"]): i for i in selectors.agreement_items(study=three["study"])
    }
    assert items[(1, "tube")]["gold"] == "T" and items[(1, "box")]["gold"] == ""


def test_kappa_of_the_demo_matches_statsmodels(annotated_demo):
    """Cross-check the engine's figures on the demo annotations with statsmodels directly."""
    labels = selectors.annotator_label_table(study=annotated_demo)
    wide = labels.pivot_table(
        index=["monologue", "utterance", "object"],
        columns="annotator",
        values="status",
        aggfunc="first",
    )
    codes = wide.replace({"N": 0, "M": 1, "T": 2}).to_numpy(dtype=int)
    assert codes.shape == (128, 3)
    summary = selectors.agreement_summary(study=annotated_demo)
    table, _ = aggregate_raters(codes, n_cat=3)
    assert summary["fleiss_kappa"] == pytest.approx(fleiss_kappa(table, method="fleiss"))
    assert (summary["n_items"], summary["n_annotators"]) == (128, 3)
    pair = summary["pairwise_cohen"][0]
    square = pd.crosstab(wide[pair["a"]], wide[pair["b"]]).reindex(
        index=["N", "M", "T"], columns=["N", "M", "T"], fill_value=0
    )
    assert pair["kappa"] == pytest.approx(cohens_kappa(square.to_numpy(), return_results=False))
    assert 0.5 < summary["fleiss_kappa"] < 0.95  # plausible, imperfect agreement


def test_exports_parse_back(annotated_demo, tmp_path, researcher):
    services.adjudication_set(
        utterance=annotated_demo.monologues.get(slug="m1").utterances.get(order=1),
        scene_object=annotated_demo.scene_objects.get(slug="learner"),
        status="M",
        user=researcher,
    )
    call_command("export_annotations", "ofai-tube", str(tmp_path), stdout=io.StringIO())
    with open(tmp_path / "annotations.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == exports.ANNOTATION_COLUMNS
    first = rows[0]
    text = (
        annotated_demo.monologues.get(slug=first["monologue"])
        .utterances.get(order=int(first["utterance"]))
        .text
    )
    assert text[int(first["start"]) : int(first["end"])] == first["text"]
    assert len(rows) == len(selectors.annotation_rows(study=annotated_demo))
    assert any(";" in r["objects"] for r in rows) and {r["topic"] for r in rows} == {
        "true",
        "false",
    }
    linguistic = pd.read_csv(tmp_path / "linguistic.csv")
    assert validate_linguistic(linguistic) == []
    expected = selectors.linguistic_table(study=annotated_demo, source="gold")
    assert np.allclose(linguistic[["N", "M", "T"]], expected[["N", "M", "T"]])
    learner = linguistic[
        (linguistic.monologue == "m1")
        & (linguistic.utterance == 1)
        & (linguistic.object == "learner")
    ]
    assert learner[["N", "M", "T"]].to_numpy().tolist() == [[0, 1, 0]]
    agreement = json.loads((tmp_path / "agreement.json").read_text())
    assert agreement["schema"] == "givenness.agreement/1"
    assert agreement["fleiss_kappa"] == pytest.approx(
        selectors.agreement_summary(study=annotated_demo)["fleiss_kappa"]
    )


def test_export_command_rejects_an_unknown_study(db, tmp_path):
    from django.core.management.base import CommandError

    with pytest.raises(CommandError, match="No study with the slug 'nope'"):
        call_command("export_annotations", "nope", str(tmp_path))


def test_mention_rows_is_the_engines_plain_mentions_table(three):
    rows = selectors.mention_rows(study=three["study"])
    assert list(rows.columns[:5]) == ["monologue", "utterance", "annotator", "objects", "topic"]
    assert len(rows) == 5
    first = rows.iloc[0]
    assert (first.monologue, first.utterance, first.objects, bool(first.topic)) == (
        "m1",
        1,
        ["tube"],
        True,
    )


def test_settings_loaded_with_the_study_need_no_query(small_study, django_assert_num_queries):
    def loaded():
        return Study.objects.select_related("annotation_settings").get(pk=small_study["study"].pk)

    study = loaded()
    with django_assert_num_queries(0):
        assert selectors.annotation_settings_for(study=study).assignment_mode == "everyone"
    services.annotation_settings_update(
        study=small_study["study"], max_topics=3, assignment_mode="explicit"
    )
    study = loaded()
    with django_assert_num_queries(0):
        assert selectors.annotation_settings_for(study=study).max_topics == 3


def test_highlight_segments_and_the_export_count_code_points(db, tmp_path):
    """An emoji before a span moves it by its code points, as the API stores the offsets."""
    from tests.factories import SceneObjectFactory, UtteranceFactory

    text = "Take the 👍🏽 tube e\u0301 and then the box"
    utterance = UtteranceFactory(text=text)
    study = utterance.monologue.study
    tube = SceneObjectFactory(study=study, slug="tube")
    annotator = AnnotatorFactory(username="ann")
    for word in ("tube", "e\u0301"):
        start = text.index(word)
        services.mention_create(
            annotator=annotator,
            utterance=utterance,
            start=start,
            end=start + len(word),
            text=word,
            object_ids=[tube.id],
        )
    services.submission_submit(annotator=annotator, monologue=utterance.monologue)
    spans = selectors.spans_by_item(study=study)[(utterance.monologue.slug, utterance.order, "ann")]
    assert presenters.highlight_segments(text, spans, "tube") == [
        {"text": "Take the 👍🏽 ", "mark": ""},
        {"text": "tube", "mark": "linked"},
        {"text": " ", "mark": ""},
        {"text": "e\u0301", "mark": "linked"},
        {"text": " and then the box", "mark": ""},
    ]
    out = io.StringIO()
    exports.write_annotations_csv(study=study, out=out)
    rows = list(csv.DictReader(io.StringIO(out.getvalue())))
    assert [(int(r["start"]), int(r["end"]), r["text"]) for r in rows] == [
        (12, 16, "tube"),
        (17, 19, "e\u0301"),
    ]
    assert all(text[int(r["start"]) : int(r["end"])] == r["text"] for r in rows)
