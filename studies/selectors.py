"""Read queries over the study material."""

from django.db.models import Count, QuerySet

from studies.models import Study, StudyChange


def study_list() -> QuerySet[Study]:
    """Return every study with its numbers of objects and monologues."""
    return Study.objects.annotate(
        n_objects=Count("scene_objects", distinct=True),
        n_monologues=Count("monologues", distinct=True),
    ).order_by("slug")


def study_changes(*, study: Study, limit: int = 10) -> list[StudyChange]:
    """Return the study's latest recorded changes, newest first, with who made them."""
    return list(study.changes.select_related("user").order_by("-at", "-id")[:limit])
