"""The agreement page's presentation: which items it lists and each annotator's column."""

import pytest

from annotator import presenters


def row(annotator, start, end, objects, *, topic=False, note="", unsure=False):
    """Return a submitted mention of utterance 1 of m1 as spans_by_item gives it."""
    return {
        "monologue": "m1",
        "utterance": 1,
        "annotator": annotator,
        "start": start,
        "end": end,
        "objects": objects,
        "topic": topic,
        "note": note,
        "unsure": unsure,
    }


def item(scene_object, labels):
    return {
        "monologue": "m1",
        "utterance": 1,
        "object": scene_object,
        "text": "Take the tube now",
        "labels": labels,
        "unanimous": len(set(labels.values())) == 1,
    }


ITEMS = [
    item("tube", {"ann": "T", "bob": "M"}),
    item("box", {"ann": "N", "bob": "N"}),
    item("cup", {"ann": "M", "bob": "M"}),
]
SPANS = {
    ("m1", 1, "ann"): [row("ann", 5, 13, ["tube"], topic=True)],
    ("m1", 1, "bob"): [row("bob", 5, 13, ["tube"]), row("bob", 0, 4, ["cup"], note="or the box?")],
}


def test_highlight_segments_marks_linked_topic_and_other_spans():
    spans = [
        {"start": 0, "end": 4, "objects": ["box"], "topic": False},
        {"start": 5, "end": 13, "objects": ["tube"], "topic": True},
    ]
    segments = presenters.highlight_segments("Take the tube now", spans, "tube")
    assert segments == [
        {"text": "Take", "mark": "other"},
        {"text": " ", "mark": ""},
        {"text": "the tube", "mark": "topic"},
        {"text": " now", "mark": ""},
    ]


def test_a_linked_span_outshines_another_over_the_same_words():
    spans = [row("ann", 0, 8, ["box"]), row("ann", 5, 13, ["tube"])]
    assert presenters.highlight_segments("Take the tube now", spans, "tube") == [
        {"text": "Take ", "mark": "other"},
        {"text": "the tube", "mark": "linked"},
        {"text": " now", "mark": ""},
    ]


@pytest.mark.parametrize(
    ("show", "objects"),
    [
        ("disagreements", ["tube"]),
        ("mentioned", ["tube", "cup"]),
        ("remarks", ["cup"]),
        ("all", ["tube", "box", "cup"]),
    ],
)
def test_the_show_filter_keeps_its_items_in_order(show, objects):
    shown = presenters.agreement_items_shown(ITEMS, SPANS, show)
    assert [i["object"] for i in shown] == objects


def test_one_column_per_annotator_with_label_highlights_and_every_remark():
    ann, bob, cat = presenters.agreement_columns(ITEMS[0], SPANS, ["ann", "bob", "cat"])
    assert (ann["annotator"], ann["status"], ann["remarks"]) == ("ann", "T", [])
    assert [s["mark"] for s in ann["segments"]] == ["", "topic", ""]
    assert bob["status"] == "M"
    assert [s["mark"] for s in bob["segments"]] == ["other", "", "linked", ""]
    # Bob's doubt concerns the cup, and stands beside the tube too.
    assert [r["note"] for r in bob["remarks"]] == ["or the box?"]
    assert (cat["status"], cat["segments"], cat["remarks"]) == (
        "",
        [{"text": "Take the tube now", "mark": ""}],
        [],
    )
