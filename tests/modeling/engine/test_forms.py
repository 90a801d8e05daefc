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
