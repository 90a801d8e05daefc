"""Import a study bundle folder."""

from pathlib import Path

from django.contrib.auth.models import User
from django.core.management.base import BaseCommand, CommandError

from core.roles import is_researcher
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
        parser.add_argument(
            "--owner",
            help="The researcher (a username) who owns the study; without one, every researcher "
            "may open it until someone claims it on its people page.",
        )

    def handle(
        self, *args, directory: Path, slug: str | None, live: bool, owner: str | None, **options
    ):
        owner_user = None
        if owner is not None:
            owner_user = User.objects.filter(username=owner).first()
            if owner_user is None or not is_researcher(owner_user):
                raise CommandError(f"--owner: {owner} is not a researcher's username")
        try:
            study = study_import(
                directory=directory,
                slug=slug,
                status=Study.LIVE if live else Study.DRAFT,
                owner=owner_user,
            )
        except BundleError as error:
            for problem in error.problems:
                self.stderr.write(problem)
            raise CommandError(
                f"{len(error.problems)} problem(s) in the bundle; nothing was imported"
            ) from None
        self.stdout.write(f"Imported study {study.slug}: {study.title} ({study.status})")
