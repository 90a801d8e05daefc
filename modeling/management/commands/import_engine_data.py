"""Load a data set in the engine's two-CSV format into a study (or a new one), all or nothing."""

from pathlib import Path

from django.core.management.base import BaseCommand, CommandError

from modeling.engine.inputs import InputError
from modeling.engine.io import read_linguistic, read_responses
from modeling.services import ModelingError, engine_data_import


class Command(BaseCommand):
    help = (
        "Import a linguistic.csv and responses.csv: statuses become adjudicated gold, "
        "participants are flagged as imported. Into an existing study whose monologue and "
        "object ids match, or with --create into a new study named by the data set's ids. "
        "Every problem is reported with its file and line, and then nothing is written."
    )

    def add_arguments(self, parser):
        parser.add_argument("slug", help="The study's slug (a new one with --create).")
        parser.add_argument("--linguistic", type=Path, required=True, help="linguistic.csv")
        parser.add_argument("--responses", type=Path, required=True, help="responses.csv")
        parser.add_argument(
            "--create", action="store_true", help="Create the study from the data set's ids."
        )
        parser.add_argument(
            "--argmax",
            action="store_true",
            help="Store the most probable status of rows that are not one-hot (lossy).",
        )

    def handle(self, *args, **options):
        problems = []
        linguistic = responses = None
        try:
            linguistic = read_linguistic(options["linguistic"])
        except InputError as error:
            problems += error.problems
        try:
            responses = read_responses(options["responses"])
        except InputError as error:
            problems += error.problems
        if problems:
            raise CommandError("\n".join(problems))
        try:
            study, n_gold, n_participants = engine_data_import(
                slug=options["slug"],
                linguistic=linguistic,
                responses=responses,
                create=options["create"],
                argmax=options["argmax"],
                linguistic_source=str(options["linguistic"]),
                responses_source=str(options["responses"]),
            )
        except ModelingError as error:
            raise CommandError("\n".join(error.problems)) from None
        action = "Created" if options["create"] else "Imported into"
        self.stdout.write(
            f"{action} study {study.slug}: {n_gold} gold statuses, "
            f"{n_participants} imported participants."
        )
