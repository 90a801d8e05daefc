"""Template filters of the agreement page's κ figures."""

from django import template

register = template.Library()


@register.filter
def of_object(per_object: dict[str, float | None], slug: str) -> float | None:
    """Return the κ of the object slug from a per-object table (None when it has none)."""
    return per_object.get(slug)
