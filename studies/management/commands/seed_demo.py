"""Load the demo study and, with DEBUG on, the demo accounts; safe to run again."""

from pathlib import Path

from django.conf import settings
from django.contrib.auth.models import User
from django.core.management.base import BaseCommand
from django.db import transaction

from studies.alignment import recording_align_execute
from studies.bundles import study_import
from studies.demo_accounts import DEMO_RESEARCHER, demo_accounts_create
from studies.demo_seeders import demo_seeders
from studies.memberships import study_owner_give
from studies.models import Recording, Study, StudyMembership

DEMO_SLUG = "ofai-tube"
DEMO_BUNDLE = Path(__file__).resolve().parents[2] / "demo" / DEMO_SLUG
# The second, smaller demo study: a different scene and task, to train on one and test on the
# other. It comes after ofai-tube, whose data its demo runs may train on.
SECOND_DEMO_SLUG = "tea-kitchen"
DEMO_SLUGS = (DEMO_SLUG, SECOND_DEMO_SLUG)


class Command(BaseCommand):
    help = (
        "Load the demo studies ofai-tube and tea-kitchen and every app's demo data (each "
        "app's demo.py); "
        "create the demo accounts when DEBUG is on. Running it again changes nothing."
    )

    def _align(self, study: Study) -> None:
        """Align the demo's recordings now, whether or not a worker runs beside (seed time)."""
        for recording in Recording.objects.filter(
            monologue__study=study, status=Recording.Status.QUEUED
        ):
            recording = recording_align_execute(recording_id=recording.pk)
            outcome = recording.error or f"{len(recording.problems)} problem(s)"
            self.stdout.write(f"Aligned the recording of {recording.monologue.slug}: {outcome}.")

    def handle(self, *args, **options):
        with transaction.atomic():
            accounts = demo_accounts_create() if settings.DEBUG else []
            # The demo researcher owns the demo studies; without the accounts nobody does, and
            # every researcher may open them, as a study nobody has claimed.
            owner = User.objects.get(username=DEMO_RESEARCHER) if accounts else None
            for slug in DEMO_SLUGS:
                study = Study.objects.filter(slug=slug).first()
                if study is None:
                    # The demo is ready to take part in at once, as it always was.
                    study = study_import(directory=DEMO_BUNDLE.with_name(slug), status=Study.LIVE)
                    self.stdout.write(f"Imported the demo study {study.slug}.")
                    self._align(study)
                else:
                    self.stdout.write(f"The demo study {study.slug} is already there.")
                owned = study.memberships.filter(role=StudyMembership.OWNER).exists()
                if owner is not None and not owned:
                    study_owner_give(study=study, owner=owner)
                for seed in demo_seeders():
                    seed(study=study, stdout=self.stdout)
        if accounts:
            self.stdout.write("Demo accounts (username / password):")
            for username, password, role in accounts:
                self.stdout.write(f"  {username:<11} / {password:<16} ({role})")
        else:
            self.stdout.write("DEBUG is off: no demo accounts were created.")
