"""Replace platform ids older than each study's retention limit with random tokens."""

from django.core.management.base import BaseCommand

from survey.services.retention import platform_ids_pseudonymise


class Command(BaseCommand):
    help = (
        "Replace the Prolific and MTurk ids of participations older than their study's "
        '"pseudonymise platform ids after N days" with random tokens. Safe to run at any time.'
    )

    def handle(self, *args, **options):
        done = platform_ids_pseudonymise()
        for study in done:
            self.stdout.write(
                f"{study.study}: {study.participants} participation(s) pseudonymised."
            )
        if not done:
            self.stdout.write("No platform id was due.")
