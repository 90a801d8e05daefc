"""Train and evaluate a study's Cognitive Status Filter from the command line (a stored ModelRun)."""

from pathlib import Path

from django.core.management.base import BaseCommand, CommandError

from modeling import selectors
from modeling.commands import source_argument_add
from modeling.engine.fsm import FSM_VARIANTS
from modeling.engine.statuses import Q1_ONLY_OPTIONS
from modeling.services.runs import model_run_create
from studies.commands import problems_reported, study_or_error


class Command(BaseCommand):
    help = (
        "Run the paper's leave-one-out evaluation on a study's current data and store it as a "
        "model run; with --out, also write the engine's output files (evaluation.json, "
        "predictions.csv, table.csv, comparisons.csv, report.md)."
    )

    # The system checks load every URL module, seconds of a run that touches no URL: data only.
    requires_system_checks = []

    def add_arguments(self, parser):
        parser.add_argument("slug", help="The study's slug.")
        parser.add_argument("--alpha", type=float, default=0.0, help="Additive smoothing (0).")
        parser.add_argument("--fsm", choices=FSM_VARIANTS, default="W", help="FSM variant (W).")
        parser.add_argument(
            "--q1-only", choices=Q1_ONLY_OPTIONS, default="in_focus", dest="q1_only"
        )
        parser.add_argument("--seed", type=int, default=0, help="Random baseline seed (0).")
        source_argument_add(parser)
        parser.add_argument("--bootstrap", type=int, default=1000, help="Replicates (1000).")
        parser.add_argument("--out", type=Path, help="Also write the engine's output files here.")

    def handle(self, *args, **options):
        study = study_or_error(options["slug"])
        with problems_reported():
            run = model_run_create(
                study=study,
                alpha=options["alpha"],
                fsm=options["fsm"],
                q1_only=options["q1_only"],
                seed=options["seed"],
                source=options["source"] or selectors.default_source(study=study),
                bootstrap=options["bootstrap"],
                out_dir=options["out"],
            )
        if run.is_pending:
            raise CommandError(
                f"run {run.pk} with these parameters is being computed by a background worker; "
                "run the command again when it has finished"
            )
        if not run.is_finished:
            raise CommandError(f"run {run.pk} failed, the data has problems:\n{run.error}")
        evaluation = run.evaluation
        self.stdout.write(
            f"Run {run.pk} of {study.slug} ({run.parameters_label}): "
            f"{run.n_participants} participants, {run.n_excluded} excluded, "
            f"{run.n_predictions} predictions."
        )
        self.stdout.write(evaluation.summary().as_text())
        if options["out"]:
            self.stdout.write(f"Wrote the engine's output files to {options['out']}.")
