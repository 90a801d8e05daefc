import pytest

from modeling.engine.forms import FORMS, form_of


@pytest.mark.parametrize(
    ("text", "form"),
    [
        ("it", "it"),
        ("Its", "it"),
        ("itself", "it"),
        ("that", "that"),
        ("This", "this"),
        ("that tube", "that_N"),
        ("this red box", "this_N"),
        ("the tube", "the_N"),
        ("The big holder", "the_N"),
        ("a tube", "a_N"),
        ("an apple", "a_N"),
        ("some glue", "a_N"),
        ("one box", "a_N"),
        ("tube", "other"),
        ("them", "other"),
        ("", "other"),
        ("  ", "other"),
        ("that,", "that"),
    ],
)
def test_a_mentions_form_is_read_from_its_first_word(text, form):
    assert form_of(text) == form


def test_every_form_read_is_one_of_the_fixed_order():
    assert {
        form_of(t) for t in ("it", "this", "that", "this x", "that x", "the x", "a x", "x")
    } == set(FORMS)


def _mentions(rows):
    import pandas as pd

    return pd.DataFrame(
        rows, columns=["monologue", "utterance", "annotator", "objects", "start", "end", "text"]
    )


def _submitted(annotators, monologue="m1", utterances=(1, 2)):
    import pandas as pd

    return pd.DataFrame(
        [(monologue, u, a) for a in annotators for u in utterances],
        columns=["monologue", "utterance", "annotator"],
    )


def test_an_expression_counts_when_half_of_the_submitting_annotators_marked_it():
    from modeling.engine.forms import forms_from_mentions

    mentions = _mentions(
        [
            ("m1", 1, "a", ["box"], 0, 7, "the box"),
            ("m1", 1, "b", ["box"], 0, 7, "the box"),  # 2 of 4: counts
            ("m1", 1, "c", ["box"], 0, 3, "the"),  # another span: 1 of 4
            ("m1", 2, "a", ["box", "tube"], 10, 12, "it"),  # 1 of 4 for each object
            ("m1", 2, "d", ["tube"], 20, 26, "a tube"),
            ("m1", 2, "c", ["tube"], 20, 26, "a tube"),
            ("m1", 2, "x", ["tube"], 20, 26, "a tube"),  # x did not submit: not counted
        ]
    )
    table = forms_from_mentions(mentions, _submitted("abcd"))
    assert table.to_dict("records") == [
        {"monologue": "m1", "utterance": 1, "object": "box", "form": "the_N"},
        {"monologue": "m1", "utterance": 2, "object": "tube", "form": "a_N"},
    ]
    # With three submitting annotators two are needed: one is not half.
    three = mentions[mentions["annotator"].isin(["a", "b", "c"])]
    assert forms_from_mentions(three, _submitted("abc"))["form"].tolist() == ["the_N"]


def test_gold_decides_whether_an_object_is_mentioned_and_keeps_a_span_for_it():
    import pandas as pd

    from modeling.engine.forms import forms_from_mentions

    mentions = _mentions(
        [
            ("m1", 1, "a", ["box"], 0, 7, "the box"),
            ("m1", 1, "b", ["box"], 0, 7, "the box"),
            ("m1", 2, "a", ["tube"], 4, 6, "it"),  # 1 of 3: not counted by the annotators
            ("m1", 2, "b", ["tube"], 0, 4, "that"),  # 1 of 3 too, but earlier in the text
        ]
    )
    gold = pd.DataFrame(
        [("m1", 1, "box", "N"), ("m1", 2, "tube", "M")],
        columns=["monologue", "utterance", "object", "status"],
    )
    assert forms_from_mentions(mentions, _submitted("abc"), gold=gold).to_dict("records") == [
        {"monologue": "m1", "utterance": 2, "object": "tube", "form": "that"}
    ]


def test_no_mentions_give_an_empty_forms_table():
    from modeling.engine.forms import forms_from_mentions

    table = forms_from_mentions(_mentions([]), _submitted("ab"))
    assert list(table.columns) == ["monologue", "utterance", "object", "form"]
    assert len(table) == 0


def test_with_probe_points_inside_an_utterance_an_expression_belongs_to_the_step_its_span_ends_in():
    import pandas as pd

    from modeling.engine.forms import forms_from_mentions

    text = "Take the tube and insert it there"
    mentions = pd.DataFrame(
        [
            # Both annotators mark "the tube" (ends at 13) and "it" (ends at 27).
            {"monologue": "m1", "utterance": 1, "annotator": a, "objects": "tube", **span}
            for a in ("a1", "a2")
            for span in (
                {"start": 5, "end": 13, "text": "the tube"},
                {"start": 25, "end": 27, "text": "it"},
            )
        ]
    )
    utterances = pd.DataFrame(
        [{"monologue": "m1", "utterance": u, "annotator": a} for a in ("a1", "a2") for u in (1, 2)]
    )
    # A probe point after "insert it" (offset 27) cuts utterance 1 into steps 1 and 2.
    steps = pd.DataFrame(
        [("m1", 1, 1, 27), ("m1", 1, 2, len(text)), ("m1", 2, 3, 10)],
        columns=["monologue", "utterance", "step", "end"],
    )
    plain = forms_from_mentions(mentions, utterances)
    assert plain[["utterance", "form"]].values.tolist() == [[1, "the_N"], [1, "it"]]
    stepped = forms_from_mentions(mentions, utterances, steps=steps)
    assert stepped[["utterance", "form"]].values.tolist() == [[1, "the_N"], [1, "it"]]
    later = steps.assign(end=[20, len(text), 10])
    moved = forms_from_mentions(mentions, utterances, steps=later)
    assert moved[["utterance", "form"]].values.tolist() == [[1, "the_N"], [2, "it"]]
