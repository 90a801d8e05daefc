"""Load a data set in the engine's two-CSV format into a study (or a new one), all or nothing."""

from pathlib import Path

from django.core.management.base import BaseCommand

from modeling.imports import engine_data_import, engine_files_read
from studies.commands import problems_reported


class Command(BaseCommand):
    help = (
        "Import a linguistic.csv and responses.csv: the table is kept as read (fractional rows "
        "too) as the study's imported source, and also as adjudicated gold when every row is "
        "one-hot; participants are flagged as imported. Into an existing study whose monologue and "
        "object ids match, or with --create into a new study named by the data set's ids. "
        "Every problem is reported with its file and line, and then nothing is written."
    )

    # The system checks load every URL module, seconds of a run that touches no URL: data only.
    requires_system_checks = []

    def add_arguments(self, parser):
        parser.add_argument("slug", help="The study's slug (a new one with --create).")
        parser.add_argument("--linguistic", type=Path, required=True, help="linguistic.csv")
        parser.add_argument("--responses", type=Path, required=True, help="responses.csv")
        parser.add_argument(
            "--create", action="store_true", help="Create the study from the data set's ids."
        )

    def handle(self, *args, **options):
        with problems_reported():
            linguistic, responses = engine_files_read(
                linguistic=options["linguistic"], responses=options["responses"]
            )
            study, n_statuses, n_participants = engine_data_import(
                slug=options["slug"],
                linguistic=linguistic,
                responses=responses,
                create=options["create"],
                linguistic_source=str(options["linguistic"]),
                responses_source=str(options["responses"]),
            )
        action = "Created" if options["create"] else "Imported into"
        self.stdout.write(
            f"{action} study {study.slug}: {n_statuses} linguistic statuses, "
            f"{n_participants} imported participants."
        )
