"""What every management command shares: finding the study it is given."""

from django.core.management.base import CommandError

from studies.models import Study


def study_or_error(slug: str) -> Study:
    """Return the study with slug, or raise the one CommandError every command gives."""
    study = Study.objects.filter(slug=slug).first()
    if study is None:
        raise CommandError(f"No study with the slug {slug!r}.")
    return study
