"""Read queries over the study material."""

from django.db.models import Count, QuerySet

from studies.models import Study


def study_list() -> QuerySet[Study]:
    """Return every study with its numbers of objects and monologues."""
    return Study.objects.annotate(
        n_objects=Count("scene_objects", distinct=True),
        n_monologues=Count("monologues", distinct=True),
    ).order_by("slug")
