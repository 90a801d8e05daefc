"""Referring forms read from a mention's words (DESIGN.md protocol 3, step 24)."""

from __future__ import annotations

import re

# The forms in their fixed order: ties between forms (the majority model) break by it.
FORMS = ("it", "this", "that", "this_N", "that_N", "the_N", "a_N", "other")
IT_WORDS = frozenset({"it", "its", "itself"})
INDEFINITE_WORDS = frozenset({"a", "an", "some", "one"})
WORD = re.compile(r"[\w']+")


def form_of(text: str) -> str:
    """Return the referring form of a mention's text, one of FORMS."""
    words = WORD.findall(text.lower())
    if not words:
        return "other"
    first = words[0]
    if first in IT_WORDS:
        return "it"
    if first in ("this", "that"):
        return first if len(words) == 1 else f"{first}_N"
    if first == "the":
        return "the_N"
    if first in INDEFINITE_WORDS:
        return "a_N"
    return "other"
