"""Linguistic statuses per step, for probe points inside utterances (design.md step 21)."""

import pandas as pd
import pytest

from modeling.engine.linguistic import linguistic_from_mentions, linguistic_from_steps, step_gold

OBJECTS = ["box", "tube"]
# Utterance 1 of m1, "take the tube and turn it" + " then the box", is cut after "it" (26).
MENTIONS = pd.DataFrame(
    [
        # monologue, utterance, annotator, objects, topic, start, end
        ("m1", 1, "k1", ["tube"], True, 5, 13),  # "the tube": step 1
        ("m1", 1, "k1", ["tube"], False, 24, 26),  # "it", ending exactly at the cut: step 1
        ("m1", 1, "k1", ["box"], False, 32, 39),  # "the box": step 2
        ("m1", 1, "k2", ["box"], True, 32, 39),  # k2's topic is the box, in step 2
        ("m1", 2, "k2", ["tube"], False, 0, 2),
    ],
    columns=["monologue", "utterance", "annotator", "objects", "topic", "start", "end"],
)
UTTERANCES = pd.DataFrame(
    [("m1", t, k) for t in (1, 2) for k in ("k1", "k2")],
    columns=["monologue", "utterance", "annotator"],
)
STEPS = pd.DataFrame(
    [("m1", 1, 1, 26), ("m1", 1, 2, 39), ("m1", 2, 3, 20)],
    columns=["monologue", "utterance", "step", "end"],
)
ONE_STEP_EACH = pd.DataFrame(
    [("m1", 1, 1, 39), ("m1", 2, 2, 20)], columns=["monologue", "utterance", "step", "end"]
)


def rows(table):
    return {(r.utterance, r.object): (r.N, r.M, r.T) for r in table.itertuples()}


def test_a_mention_belongs_to_the_step_in_which_it_ends_and_topics_count_per_utterance():
    table = linguistic_from_steps(MENTIONS, UTTERANCES, OBJECTS, STEPS)
    found = rows(table)
    assert sorted({u for u, _ in found}) == [1, 2, 3]
    # Step 1: k1 mentions the tube, k1's one topic of utterance 1 links the tube -> T; k2 N.
    assert found[(1, "tube")] == pytest.approx((0.5, 0.0, 0.5))
    assert found[(1, "box")] == pytest.approx((1.0, 0.0, 0.0))
    # Step 2: the box; k1's utterance topic is the tube (M), k2's is the box (T).
    assert found[(2, "box")] == pytest.approx((0.0, 0.5, 0.5))
    assert found[(2, "tube")] == pytest.approx((1.0, 0.0, 0.0))
    # Step 3 is utterance 2: k2 mentions the tube without a topic.
    assert found[(3, "tube")] == pytest.approx((0.5, 0.5, 0.0))
    assert len(table) == 6


def test_one_step_per_utterance_is_the_paper_table():
    by_steps = linguistic_from_steps(MENTIONS, UTTERANCES, OBJECTS, ONE_STEP_EACH)
    paper = linguistic_from_mentions(MENTIONS, UTTERANCES, OBJECTS)
    pd.testing.assert_frame_equal(by_steps, paper)


def test_gold_of_an_utterance_goes_to_its_steps_where_the_object_is_mentioned():
    gold = pd.DataFrame(
        [("m1", 1, "tube", "T"), ("m1", 1, "box", "N"), ("m1", 2, "box", "M")],
        columns=["monologue", "utterance", "object", "status"],
    )
    found = rows(linguistic_from_steps(MENTIONS, UTTERANCES, OBJECTS, STEPS, gold=gold))
    assert found[(1, "tube")] == (0, 0, 1)  # mentioned in step 1: gold there
    assert found[(2, "tube")] == (1, 0, 0)  # not mentioned in step 2: stays N
    assert found[(1, "box")] == found[(2, "box")] == (1, 0, 0)  # gold N: every step
    assert found[(3, "box")] == (0, 1, 0)  # nobody mentioned it: the utterance's last step
    only = step_gold(gold, STEPS)
    assert set(zip(only.utterance, only.object, only.status, strict=True)) == {
        (2, "tube", "T"),
        (1, "box", "N"),
        (2, "box", "N"),
        (3, "box", "M"),
    }


def test_a_mention_in_an_utterance_without_steps_is_refused():
    with pytest.raises(ValueError, match="has no steps"):
        linguistic_from_steps(MENTIONS, UTTERANCES, OBJECTS, STEPS[STEPS.utterance == 1])
