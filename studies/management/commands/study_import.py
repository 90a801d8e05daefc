"""Import a study bundle folder."""

from pathlib import Path

from django.core.management.base import BaseCommand, CommandError

from studies.bundles import BundleError, study_import
from studies.models import Study


class Command(BaseCommand):
    help = "Import the bundle in DIR as a new study; a bad bundle is reported and not written."

    def add_arguments(self, parser):
        parser.add_argument("directory", type=Path)
        parser.add_argument("--slug", help="Import under this slug instead of the bundle's.")
        parser.add_argument(
            "--live",
            action="store_true",
            help="Open the study to participants at once (else it is a draft to check and launch).",
        )

    def handle(self, *args, directory: Path, slug: str | None, live: bool, **options):
        try:
            study = study_import(
                directory=directory, slug=slug, status=Study.LIVE if live else Study.DRAFT
            )
        except BundleError as error:
            for problem in error.problems:
                self.stderr.write(problem)
            raise CommandError(
                f"{len(error.problems)} problem(s) in the bundle; nothing was imported"
            ) from None
        self.stdout.write(f"Imported study {study.slug}: {study.title} ({study.status})")
