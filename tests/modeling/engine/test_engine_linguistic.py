"""Linguistic statuses from mentions (docs/design.md step 3), annotator labels and agreement."""

import pandas as pd
import pytest

from modeling.engine import agreement, annotator_labels, code_answers, linguistic_from_mentions

OBJECTS = ["box", "tube"]
MENTIONS = pd.DataFrame(
    [
        # monologue, utterance, annotator, objects, topic
        ("m1", 1, "k1", ["tube"], True),
        ("m1", 1, "k1", ["box"], True),  # two topic mentions: tube and box get T 1/2 each
        ("m1", 1, "k2", "tube", True),
        ("m1", 1, "k2", "box", False),
        ("m1", 2, "k1", ("tube", "box"), False),
        ("m1", 2, "k3", ["tube"], True),  # k3 did not submit m1: ignored
    ],
    columns=["monologue", "utterance", "annotator", "objects", "topic"],
)
UTTERANCES = pd.DataFrame(
    [("m1", t, k) for t in (1, 2) for k in ("k1", "k2")],
    columns=["monologue", "utterance", "annotator"],
)


def test_linguistic_from_mentions_by_hand():
    table = linguistic_from_mentions(MENTIONS, UTTERANCES, OBJECTS)
    assert list(table.columns) == ["monologue", "utterance", "object", "N", "M", "T"]
    rows = {(r.utterance, r.object): (r.N, r.M, r.T) for r in table.itertuples()}
    # u1 box: k1 T 1/2 M 1/2; k2 M (its only topic mention links tube) -> mean (0, 3/4, 1/4)
    assert rows[(1, "box")] == pytest.approx((0, 0.75, 0.25))
    # u1 tube: k1 T 1/2 M 1/2; k2 T 1 -> (0, 1/4, 3/4)
    assert rows[(1, "tube")] == pytest.approx((0, 0.25, 0.75))
    # u2: k1 links both without a topic (M); k2 mentions nothing (N) -> (1/2, 1/2, 0)
    assert rows[(2, "box")] == pytest.approx((0.5, 0.5, 0))
    assert rows[(2, "tube")] == pytest.approx((0.5, 0.5, 0))
    assert len(table) == 4


def test_gold_replaces_the_mean():
    gold = pd.DataFrame(
        [("m1", 2, "tube", "T")], columns=["monologue", "utterance", "object", "status"]
    )
    table = linguistic_from_mentions(MENTIONS, UTTERANCES, OBJECTS, gold=gold)
    row = table[(table.utterance == 2) & (table.object == "tube")].iloc[0]
    assert (row["N"], row["M"], row["T"]) == (0, 0, 1)
    with pytest.raises(ValueError):
        bad = gold.assign(utterance=9)
        linguistic_from_mentions(MENTIONS, UTTERANCES, OBJECTS, gold=bad)


def test_unknown_objects_in_mentions_are_rejected():
    with pytest.raises(ValueError, match="ghost"):
        linguistic_from_mentions(
            MENTIONS.assign(objects=[["ghost"]] * len(MENTIONS)), UTTERANCES, OBJECTS
        )


def test_annotator_labels_take_the_most_given_category():
    labels = annotator_labels(MENTIONS, UTTERANCES, OBJECTS)
    got = {(r.utterance, r.object, r.annotator): r.status for r in labels.itertuples()}
    assert got == {
        (1, "box", "k1"): "T",
        (1, "box", "k2"): "M",
        (1, "tube", "k1"): "T",
        (1, "tube", "k2"): "T",
        (2, "box", "k1"): "M",
        (2, "box", "k2"): "N",
        (2, "tube", "k1"): "M",
        (2, "tube", "k2"): "N",
    }
    result = agreement(labels)
    assert result.n_items == 4 and result.n_annotators == 2
    assert set(result.per_object) == set(OBJECTS)
    assert [(p["a"], p["b"]) for p in result.pairwise_cohen] == [("k1", "k2")]
    assert set(result.to_dict()) == {
        "fleiss_kappa",
        "per_category",
        "per_object",
        "pairwise_cohen",
        "n_items",
        "n_annotators",
    }


def test_code_answers():
    objects = ["a", "b", "c"]
    assert code_answers("a", ["a", "b"], objects) == {"a": "I", "b": "A", "c": "F"}
    assert code_answers("a", [], objects) == {"a": "I", "b": "F", "c": "F"}
    assert code_answers("a", [], objects, q1_only="exclude") == {"a": None, "b": "F", "c": "F"}
    assert code_answers(None, ["c"], objects) == {"a": "F", "b": "F", "c": "A"}
    with pytest.raises(ValueError):
        code_answers("a", [], objects, q1_only="drop")
