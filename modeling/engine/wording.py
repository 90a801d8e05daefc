"""Referring forms turned into words: "that" plus an object's name gives "that tube"."""

from __future__ import annotations

from modeling.engine.forms import FORMS

# English picks "a" or "an" by the first sound, not the first letter: "a unit", "an hour".
AN_BEFORE = ("hour", "honest", "honour", "honor", "heir", "herb")
A_BEFORE = ("uni", "use", "usu", "uti", "eu", "ewe", "one", "once")
VOWELS = "aeiou"
# "other" is whatever a speaker said that is none of the forms: it has no words of its own.
SAYABLE = tuple(f for f in FORMS if f != "other")
# Where a continuation's form goes: "Now put {form} in the holder."
FORM_PLACEHOLDER = "{form}"


def indefinite_article(noun: str) -> str:
    """Return "a" or "an" for noun, by the sound it starts with."""
    word = noun.strip().lower()
    if word.startswith(AN_BEFORE):
        return "an"
    if word.startswith(A_BEFORE):
        return "a"
    return "an" if word[:1] in VOWELS else "a"


def form_words(form: str, noun: str) -> str:
    """Return the words of form for an object called noun ("that_N", "tube" -> "that tube")."""
    noun = " ".join(noun.split())
    if form not in SAYABLE:
        raise ValueError(f"form {form!r} has no words; use one of {', '.join(SAYABLE)}")
    if form in ("it", "this", "that"):
        return form
    if not noun:
        raise ValueError(f"form {form!r} needs the object's name")
    if form == "a_N":
        return f"{indefinite_article(noun)} {noun}"
    return f"{form.removesuffix('_N')} {noun}"


def continuation_text(template: str, form: str, noun: str) -> str:
    """Return template with its placeholder replaced by the form's words, capitalised first."""
    words = form_words(form, noun)
    before, _, after = template.partition(FORM_PLACEHOLDER)
    if not before.strip():
        # The form opens the sentence: "{form} goes in the holder." -> "It goes in the holder."
        words = words[:1].upper() + words[1:]
    return f"{before}{words}{after}"
