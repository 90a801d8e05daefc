"""Import participants from a responses.csv file into a study (flagged as imported)."""

from django.core.management.base import BaseCommand

from modeling.engine.io import read_responses
from studies.commands import problems_reported, study_or_error
from survey.services.imports import participants_import


class Command(BaseCommand):
    help = (
        "Import completed participants from a responses.csv file "
        "(participant,monologue,prefix,q1,q2,attention_passed[,question_order]); all rows or none."
    )

    def add_arguments(self, parser):
        parser.add_argument("study", help="Slug of the study.")
        parser.add_argument("file", help="The responses.csv file.")

    def handle(self, *args, **options):
        study = study_or_error(options["study"])
        with problems_reported("Nothing was imported:\n"):
            # The engine owns the file format: its reader names the line of every fault.
            frame = read_responses(options["file"])
            n = participants_import(study=study, rows=frame, source=options["file"])
        self.stdout.write(f"Imported {n} participants into {study.slug}.")
