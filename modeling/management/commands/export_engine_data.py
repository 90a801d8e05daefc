"""Write a study's linguistic.csv and responses.csv (and forms.csv), the engine's input files."""

from pathlib import Path

from django.core.management.base import BaseCommand

from modeling import selectors
from modeling.commands import source_argument_add
from modeling.services.data import engine_data_export
from studies.commands import problems_reported, study_or_error


class Command(BaseCommand):
    help = (
        "Write the study's linguistic.csv and responses.csv into DIR, and its forms.csv when "
        "its runs evaluate the form models, in the format `python -m modeling.engine evaluate` "
        "reads."
    )

    def add_arguments(self, parser):
        parser.add_argument("slug", help="The study's slug.")
        parser.add_argument("directory", type=Path, help="Folder to write into (created).")
        source_argument_add(parser)

    def handle(self, *args, **options):
        study = study_or_error(options["slug"])
        with problems_reported():
            paths = engine_data_export(
                study=study,
                directory=options["directory"],
                source=options["source"] or selectors.default_source(study=study),
            )
        for path in paths:
            self.stdout.write(f"Wrote {path}.")
