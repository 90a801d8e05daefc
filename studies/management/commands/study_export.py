"""Export a study as a bundle folder."""

from pathlib import Path

from django.core.management.base import BaseCommand, CommandError

from studies.bundles import study_export
from studies.models import Study


class Command(BaseCommand):
    help = "Write study SLUG as a bundle (study.json + media files) into DIR."

    def add_arguments(self, parser):
        parser.add_argument("slug")
        parser.add_argument("directory", type=Path)

    def handle(self, *args, slug: str, directory: Path, **options):
        try:
            study = Study.objects.get(slug=slug)
        except Study.DoesNotExist:
            raise CommandError(f"no study with slug {slug!r}") from None
        path = study_export(study=study, directory=directory)
        self.stdout.write(f"Exported {study.slug} to {path}")
