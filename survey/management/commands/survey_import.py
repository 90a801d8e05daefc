"""Import participants from a responses.csv file into a study (flagged as imported)."""

from django.core.management.base import BaseCommand, CommandError

from modeling.engine.cells import read_dicts
from studies.models import Study
from survey.services import ImportProblems, participants_import


class Command(BaseCommand):
    help = (
        "Import completed participants from a responses.csv file "
        "(participant,monologue,prefix,q1,q2,attention_passed); all rows or none."
    )

    def add_arguments(self, parser):
        parser.add_argument("study", help="Slug of the study.")
        parser.add_argument("file", help="The responses.csv file.")

    def handle(self, *args, **options):
        study = Study.objects.filter(slug=options["study"]).first()
        if study is None:
            raise CommandError(f"No study with the slug {options['study']!r}.")
        try:
            with open(options["file"], newline="", encoding="utf-8") as stream:
                rows = read_dicts(stream)
        except OSError as error:
            raise CommandError(f"{options['file']}: {error.strerror}") from error
        try:
            n = participants_import(study=study, rows=rows)
        except ImportProblems as error:
            raise CommandError(
                "Nothing was imported:\n"
                + "\n".join(f"{options['file']}: {p}" for p in error.problems)
            ) from error
        self.stdout.write(f"Imported {n} participants into {study.slug}.")
