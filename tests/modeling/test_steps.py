"""The engine's data per step (protocol 3, step 21) on the second demo study, against a table made by hand."""

import json
from collections import defaultdict

import pandas as pd
import pytest

from annotator.demo import DEMO_FILES
from annotator.selectors import SubmittedAnnotations, linguistic_table
from annotator.suggester import span_offsets
from modeling.engine import evaluate
from modeling.engine.linguistic import linguistic_from_mentions
from modeling.selectors import engine_tables
from studies.models import ProbePoint, Study
from studies.steps import study_steps

pytestmark = pytest.mark.django_db


def hand_built_linguistic(study: Study) -> pd.DataFrame:
    """Return linguistic.csv of the demo annotations, one row per step, computed by loops."""
    annotators = json.loads(DEMO_FILES[study.slug].read_text(encoding="utf-8"))["annotators"]
    objects = list(study.scene_objects.order_by("order").values_list("slug", flat=True))
    rows = []
    for monologue, steps in study_steps(study=study).items():
        starts = {}
        for step in steps:
            starts.setdefault(step.utterance, step.start)
        for step in steps:
            per_object = defaultdict(list)
            for per_monologue in annotators.values():
                marks = per_monologue[monologue].get(str(step.utterance), [])
                spans = [
                    (span_offsets(step.text, m["text"], m.get("occurrence", 1))[1], m)
                    for m in marks
                ]
                # The mentions ending in this step, and the topic marks of the whole utterance.
                here = [m for end, m in spans if step.start < end <= step.end]
                topics = [m for _, m in spans if m.get("topic")]
                for o in objects:
                    if not any(o in m["objects"] for m in here):
                        per_object[o].append((1.0, 0.0, 0.0))
                        continue
                    share = sum(o in m["objects"] for m in topics) / len(topics) if topics else 0.0
                    per_object[o].append((0.0, 1.0 - share, share))
            for o in objects:
                n = len(per_object[o])
                rows.append(
                    {
                        "monologue": monologue,
                        "utterance": step.number,
                        "object": o,
                        **{
                            s: sum(v[i] for v in per_object[o]) / n
                            for i, s in enumerate(("N", "M", "T"))
                        },
                    }
                )
    return pd.DataFrame(rows)


def test_with_an_inner_probe_point_the_results_equal_a_hand_built_table_of_steps(seeded_demo):
    study = Study.objects.get(slug="tea-kitchen")
    assert ProbePoint.objects.filter(utterance__monologue__study=study).count() == 1
    linguistic, responses = engine_tables(study=study, source="mean")
    by_hand = hand_built_linguistic(study)
    assert len(by_hand) == 5 * 10
    merged = linguistic.merge(by_hand, on=["monologue", "utterance", "object"], suffixes=("", "_"))
    assert len(merged) == len(by_hand) == len(linguistic)
    for s in "NMT":
        assert merged[s].to_numpy() == pytest.approx(merged[f"{s}_"].to_numpy(), abs=1e-12)
    # The kettle is the topic of step 1 ("... fill it") and not spoken of in step 2 ("with water.").
    kettle = linguistic[(linguistic.monologue == "m1") & (linguistic.object == "kettle")]
    assert kettle[["N", "M", "T"]].iloc[0].tolist() == [0.0, 0.0, 1.0]
    assert kettle[["N", "M", "T"]].iloc[1].tolist() == [1.0, 0.0, 0.0]
    options = {"seed": 0, "bootstrap": 50}
    ours = evaluate(linguistic, responses, **options).to_dict()
    theirs = evaluate(
        by_hand.sort_values(["monologue", "utterance", "object"]), responses, **options
    )
    assert json.dumps(ours, sort_keys=True) == json.dumps(theirs.to_dict(), sort_keys=True)
    assert sorted(responses[responses.monologue == "m1"].prefix.unique()) == [1, 2, 3, 4]


def test_without_inner_probe_points_the_table_is_the_papers(seeded_demo):
    study = Study.objects.get(slug="tea-kitchen")
    ProbePoint.objects.filter(utterance__monologue__study=study).delete()
    table = linguistic_table(study=study, source="mean")
    assert len(table) == 5 * 9
    mentions, utterances, objects = SubmittedAnnotations(study).engine_inputs
    paper = linguistic_from_mentions(mentions, utterances, objects)
    pd.testing.assert_frame_equal(table, paper.astype({"utterance": int}))
