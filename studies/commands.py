"""What every management command shares: finding its study, and reporting problems."""

from contextlib import contextmanager

from django.core.management.base import CommandError

from modeling.engine.problems import Problems
from studies.models import Study


def study_or_error(slug: str) -> Study:
    """Return the study with slug, or raise the one CommandError every command gives."""
    study = Study.objects.filter(slug=slug).first()
    if study is None:
        raise CommandError(f"No study with the slug {slug!r}.")
    return study


@contextmanager
def problems_reported(heading: str = ""):
    """Turn the Problems raised inside into the CommandError listing them, one per line."""
    try:
        yield
    except Problems as error:
        raise CommandError(heading + "\n".join(error.problems)) from None
