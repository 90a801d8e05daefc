"""Validators for study material that the database cannot check by itself."""

import re

from django.core.exceptions import ValidationError
from django.db.backends.base.operations import BaseDatabaseOperations
from django.db.models import Field, Model

COLOUR_RE = re.compile(r"^#[0-9a-fA-F]{6}$")
# \Z, not $: a slug followed by a newline must not match.
SLUG_RE = re.compile(r"^[a-z0-9]+(?:[-_][a-z0-9]+)*\Z")

# Fixed paths beside /studies/<slug>/ (studies/urls.py): a study of that slug could not be reached.
RESERVED_STUDY_SLUGS = ("import", "markdown-preview", "new")


def polygon_problems(polygon: object) -> list[str]:
    """Return what is wrong with a hotspot polygon (empty when it is valid)."""
    if not isinstance(polygon, list):
        return ["the polygon must be a list of [x, y] points"]
    problems = []
    if len(polygon) < 3:
        problems.append(f"the polygon needs at least 3 points, it has {len(polygon)}")
    for index, point in enumerate(polygon, start=1):
        if (
            not isinstance(point, list | tuple)
            or len(point) != 2
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in point)
        ):
            problems.append(f"point {index} must be a pair of numbers [x, y], not {point!r}")
        elif not all(0.0 <= v <= 1.0 for v in point):
            problems.append(
                f"point {index} {list(point)} lies outside the image: coordinates are 0..1"
            )
    return problems


def validate_polygon(polygon: object) -> None:
    """Raise ValidationError unless polygon has ≥3 points in normalised 0..1 coordinates."""
    problems = polygon_problems(polygon)
    if problems:
        raise ValidationError("; ".join(problems), code="invalid_polygon")


def validate_colour(value: str) -> None:
    """Raise ValidationError unless value is a #rrggbb colour."""
    if not COLOUR_RE.match(value or ""):
        raise ValidationError(
            f"{value!r} is not a colour of the form #rrggbb", code="invalid_colour"
        )


def alias_list(value: str) -> list[str]:
    """Return the comma-separated aliases of value, each trimmed, empty items kept as ""."""
    return [item.strip() for item in value.split(",")] if value.strip() else []


def alias_problems(value: str) -> list[str]:
    """Return why value is not a comma-separated list of aliases (empty when it is)."""
    if any(not item for item in alias_list(value)):
        return ["separate aliases by single commas; an alias between two commas is empty"]
    return []


def aliases_normalised(value: str) -> str:
    """Return value's aliases trimmed and joined by ", ", the form the database keeps."""
    return ", ".join(alias_list(value))


def field_problems(model: type[Model], name: str, value: object) -> list[str]:
    """Return why value cannot be stored in the model's field name (empty when it can)."""
    if isinstance(value, str) and "\x00" in value:
        # PostgreSQL refuses NUL in any text, and no text of a study has a use for one.
        return ["holds a NUL character (\\x00), which cannot be stored"]
    try:
        # clean() runs the field's own limits: max_length, the integer range of the database
        # in use, blank, choices and the field's validators.
        model._meta.get_field(name).clean(value, None)
    except ValidationError as error:
        return error.messages
    return []


def integer_bounds(model: type[Model], field: str = "pk") -> dict[str, int]:
    """Return min_value and max_value for a serializer or form field stored in model.field.

    The limits of the field's column that every supported database keeps (SQLite allows more
    than PostgreSQL); an id, the primary key or a key to one, starts at 1.
    """
    found: Field = model._meta.pk if field == "pk" else model._meta.get_field(field)
    is_id = found.primary_key or found.is_relation
    if found.is_relation:
        found = found.target_field
    low, high = BaseDatabaseOperations.integer_field_ranges[found.get_internal_type()]
    return {"min_value": 1 if is_id else low, "max_value": high}
