"""Agreement on cues: kappa of step 22's statuses and interval overlap, against hand computations."""

import pytest

from modeling.engine.cue_agreement import (
    KindInterval,
    cue_agreement,
    cue_labels,
    interval_overlap,
    iou,
    kind_agreement,
    kind_presence_labels,
)
from modeling.engine.cues import CueInterval

STEPS = [(0.0, 1.0), (1.0, 2.0)]
# x: a gesture at the tube in step 1 and a gaze at the holder in step 2;
# y: a gaze at the tube in step 1 and a longer gaze at the holder in step 2.
X = [CueInterval("x", "tube", "gesture", 0.2, 0.8), CueInterval("x", "holder", "gaze", 1.1, 1.5)]
Y = [CueInterval("y", "tube", "gaze", 0.5, 0.9), CueInterval("y", "holder", "gaze", 1.0, 1.6)]


def labels():
    return cue_labels(
        X + Y, monologue="m1", annotators=["x", "y"], objects=["tube", "holder"], steps=STEPS
    )


def test_each_annotator_gets_step_22s_status_per_step_and_object():
    table = labels()
    got = {(r.utterance, r.object, r.annotator): r.status for r in table.itertuples()}
    assert got == {
        (1, "tube", "x"): "gesture",
        (1, "tube", "y"): "gaze",
        (1, "holder", "x"): "none",
        (1, "holder", "y"): "none",
        (2, "tube", "x"): "none",
        (2, "tube", "y"): "none",
        (2, "holder", "x"): "gaze",
        (2, "holder", "y"): "gaze",
    }


def test_kappas_of_the_cue_statuses_match_a_hand_computation():
    result = cue_agreement(labels())
    # Cohen: p_o = 3/4; x's marginals (none, gaze, gesture) = (2, 1, 1), y's (2, 2, 0):
    # p_e = (4 + 2 + 0) / 16 = 3/8, kappa = (3/4 - 3/8) / (5/8) = 3/5.
    assert result.pairwise_cohen == [
        {"a": "x", "b": "y", "kappa": pytest.approx(0.6), "n_items": 4}
    ]
    # Fleiss: category shares 4/8, 3/8, 1/8 give P_e = 13/32; P-bar = 3/4:
    # kappa = (3/4 - 13/32) / (19/32) = 11/19.
    assert result.fleiss_kappa == pytest.approx(11 / 19)
    assert result.n_items == 4 and result.n_annotators == 2
    assert set(result.per_category) == {"none", "gaze", "gesture"}


def test_a_kind_of_the_study_gets_its_presence_kappa():
    intervals = [
        KindInterval("m1", "x", "holds up", "tube", 0.0, 0.5),
        KindInterval("m1", "y", "holds up", "tube", 0.2, 0.4),
        KindInterval("m1", "y", "holds up", "holder", 1.2, 1.4),
    ]
    table = kind_presence_labels(
        intervals,
        kind="holds up",
        monologue="m1",
        annotators=["x", "y"],
        objects=["tube", "holder"],
        steps=STEPS,
    )
    assert sorted(table.loc[table.status == "present", "annotator"]) == ["x", "y", "y"]
    # Items: (1,tube) both present, (2,holder) split, two items both absent: shares 3/8 present,
    # 5/8 absent, P_e = 34/64; P-bar = 3/4: kappa = (3/4 - 17/32) / (15/32) = 7/15.
    assert kind_agreement(table) == pytest.approx(7 / 15)


def test_intersection_over_union_of_two_intervals():
    assert iou((1.1, 1.5), (1.0, 1.6)) == pytest.approx(2 / 3)
    assert iou((0.0, 1.0), (1.0, 2.0)) == 0.0


def test_overlap_matches_the_same_kind_and_object_and_counts_the_rest_unmatched():
    intervals = [KindInterval("m1", i.annotator, i.kind, i.object, i.start, i.end) for i in X + Y]
    (pair,) = interval_overlap(intervals, annotators={"m1": ["x", "y"]})
    # Only the two gazes at the holder share kind and object: IoU 0.4 / 0.6.
    assert pair == {
        "a": "x",
        "b": "y",
        "n_monologues": 1,
        "matched": 1,
        "mean_iou": pytest.approx(2 / 3),
        "unmatched_a": 1,
        "unmatched_b": 1,
    }


def test_overlap_matches_one_to_one_the_largest_overlap_first():
    intervals = [
        KindInterval("m1", "x", "gaze", "tube", 0.0, 2.0),
        KindInterval("m1", "y", "gaze", "tube", 0.0, 1.0),  # IoU 1/2
        KindInterval("m1", "y", "gaze", "tube", 1.0, 2.5),  # IoU 1/2.5
        KindInterval("m2", "x", "gaze", "tube", 0.0, 2.0),  # m2: y did not annotate it
    ]
    (pair,) = interval_overlap(intervals, annotators={"m1": ["x", "y"], "m2": ["x"]})
    assert (pair["matched"], pair["mean_iou"]) == (1, pytest.approx(0.5))
    assert (pair["unmatched_a"], pair["unmatched_b"], pair["n_monologues"]) == (0, 1, 1)


def test_an_interval_of_someone_who_is_no_cue_annotator_is_refused():
    with pytest.raises(ValueError, match="not a cue annotator"):
        cue_labels(X, monologue="m1", annotators=["y"], objects=["tube"], steps=STEPS)


def test_the_matching_finds_what_comparing_every_pair_finds():
    import random

    from modeling.engine.cue_agreement import _matched

    def every_pair(left, right):
        candidates = sorted(
            ((iou(a, b), i, j) for i, a in enumerate(left) for j, b in enumerate(right)),
            key=lambda c: (-c[0], c[1], c[2]),
        )
        used_left, used_right, pairs = set(), set(), []
        for value, i, j in candidates:
            if value > 0 and i not in used_left and j not in used_right:
                used_left.add(i)
                used_right.add(j)
                pairs.append((i, j, value))
        return pairs

    rng = random.Random(7)
    for _ in range(200):
        left, right = (
            sorted(
                (s, s + rng.uniform(0.05, 3.0))
                for s in (rng.uniform(0, 20) for _ in range(rng.randint(0, 12)))
            )
            for _ in range(2)
        )
        assert sorted(_matched(left, right)) == sorted(every_pair(left, right))
