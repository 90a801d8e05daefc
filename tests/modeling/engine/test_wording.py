"""Forms turned into words with an object's name, and the continuation they fill."""

import pytest

from modeling.engine.forms import FORMS
from modeling.engine.wording import SAYABLE, continuation_text, form_words, indefinite_article


@pytest.mark.parametrize(
    ("form", "words"),
    [
        ("it", "it"),
        ("this", "this"),
        ("that", "that"),
        ("this_N", "this tube"),
        ("that_N", "that tube"),
        ("the_N", "the tube"),
        ("a_N", "a tube"),
    ],
)
def test_every_form_has_its_words(form, words):
    assert form_words(form, "tube") == words


def test_every_form_but_other_is_sayable():
    assert set(SAYABLE) == set(FORMS) - {"other"}
    with pytest.raises(ValueError, match="has no words"):
        form_words("other", "tube")
    with pytest.raises(ValueError, match="has no words"):
        form_words("those_N", "tube")


@pytest.mark.parametrize(
    ("noun", "article"),
    [
        ("tube", "a"),
        ("apple", "an"),
        ("egg cup", "an"),
        ("Orange box", "an"),
        ("hour glass", "an"),
        ("honest answer", "an"),
        ("unit", "a"),
        ("useful tool", "a"),
        ("European plug", "a"),
        ("one-way valve", "a"),
        ("umbrella", "an"),
        ("urn", "an"),
        ("yellow tube", "a"),
    ],
)
def test_an_goes_before_a_vowel_sound(noun, article):
    assert indefinite_article(noun) == article
    assert form_words("a_N", noun) == f"{article} {noun}"


def test_a_noun_phrase_needs_the_name_and_spaces_are_tidied():
    with pytest.raises(ValueError, match="needs the object's name"):
        form_words("the_N", "  ")
    assert form_words("it", "") == "it"
    assert form_words("that_N", " red   tube ") == "that red tube"


def test_the_continuation_is_filled_and_capitalised_where_it_opens_the_sentence():
    assert continuation_text("Now put {form} in the holder.", "that_N", "tube") == (
        "Now put that tube in the holder."
    )
    assert continuation_text("{form} goes in the holder.", "it", "tube") == (
        "It goes in the holder."
    )
    assert continuation_text("  {form} goes there.", "a_N", "apple") == "  An apple goes there."
