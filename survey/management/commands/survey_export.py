"""Write one of a study's survey exports (participants, events, responses, ratings) as CSV."""

import sys

from django.core.management.base import BaseCommand

from studies.commands import study_or_error
from survey import exports
from survey.audit import COMMAND_LINE, audit_record
from survey.models import DataAudit


class Command(BaseCommand):
    help = (
        "Write a study's survey export as CSV: participants (wide), events (long), responses "
        "or ratings."
    )

    def add_arguments(self, parser):
        parser.add_argument("study", help="Slug of the study.")
        parser.add_argument("kind", choices=sorted(exports.KINDS))
        parser.add_argument("--out", help="File to write (default: standard output).")

    def handle(self, *args, **options):
        study = study_or_error(options["study"])
        if options["out"]:
            with open(options["out"], "w", newline="", encoding="utf-8") as stream:
                n = exports.write(kind=options["kind"], study=study, stream=stream)
            self.stderr.write(f"Wrote {n} rows to {options['out']}.")
        else:
            n = exports.write(kind=options["kind"], study=study, stream=sys.stdout)
        audit_record(
            study=study,
            action=DataAudit.Action.EXPORT,
            actor=COMMAND_LINE,
            detail=f"{exports.KINDS[options['kind']]}: {n} row(s).",
        )
