"""Export a study as a bundle folder."""

from pathlib import Path

from django.core.management.base import BaseCommand

from studies.bundles import study_export
from studies.commands import study_or_error


class Command(BaseCommand):
    help = "Write study SLUG as a bundle (study.json + media files) into DIR."

    def add_arguments(self, parser):
        parser.add_argument("slug")
        parser.add_argument("directory", type=Path)

    def handle(self, *args, slug: str, directory: Path, **options):
        study = study_or_error(slug)
        path = study_export(study=study, directory=directory)
        self.stdout.write(f"Exported {study.slug} to {path}")
