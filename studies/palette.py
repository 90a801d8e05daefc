"""The colours of a study's objects: the Okabe-Ito palette, told apart with colour blindness too."""

from collections.abc import Iterable

# Okabe & Ito (2008), black last: a hotspot, outline or underline in it reads least as a colour.
OBJECT_COLOURS = (
    "#e69f00", "#56b4e9", "#009e73", "#f0e442", "#0072b2", "#d55e00", "#cc79a7", "#000000",
)  # fmt: skip


def colour_next(*, used: Iterable[str]) -> str:
    """Return the first palette colour no object uses yet; once all are used, cycle by count."""
    used = [colour.lower() for colour in used]
    free = [colour for colour in OBJECT_COLOURS if colour not in used]
    return free[0] if free else OBJECT_COLOURS[len(used) % len(OBJECT_COLOURS)]
