"""Demo data of modeling: a finished model run of each demo study, one trained on the other, a plan."""

from typing import TextIO

from modeling.models import ModelRun, StudyPlan
from modeling.services.errors import ModelingError
from modeling.services.plans import plan_create
from modeling.services.runs import model_run_create
from studies.demo_seeders import demo_seeder
from studies.models import Study

# The second demo study is also tested with tables trained on the first (a one-click try of
# train-on-one, test-on-the-other), beside its own leave-one-out models.
TRANSFER_DEMOS = {"tea-kitchen": ("ofai-tube",)}

# Small enough that seeding stays quick; the plan page simulates fuller grids.
PLAN_DEMOS = ("ofai-tube",)
DEMO_PLAN = {"grid": (2, 4, 8, 16), "replicates": 25}
DEMO_PLAN_NOTE = (
    "The demo's plan is deliberately small (4 sizes, 25 replicates each) so that seeding the demo "
    "stays fast; simulate a fuller one from the form on the plans page."
)


@demo_seeder
def seed_demo(*, study: Study, stdout: TextIO) -> None:
    """Evaluate a demo study once with the default parameters, and plan from that run."""
    run = ModelRun.objects.filter(study=study, status=ModelRun.Status.FINISHED).first()
    if run is not None:
        stdout.write(f"The demo study {study.slug} already has a model run.\n")
    else:
        try:
            run = model_run_create(study=study)
        except ModelingError as error:
            stdout.write(f"No demo model run: {' '.join(error.problems)}\n")
            return
        _report(run, study, stdout)
        if not run.is_finished:
            return
        _seed_demo_transfer(study=study, stdout=stdout)
    if study.slug in PLAN_DEMOS:
        _seed_demo_plan(study=study, run=run, stdout=stdout)


def _seed_demo_transfer(*, study: Study, stdout: TextIO) -> None:
    """Evaluate the study trained on the demo studies named for it in TRANSFER_DEMOS."""
    others = list(Study.objects.filter(slug__in=TRANSFER_DEMOS.get(study.slug, ())))
    if not others:
        return
    try:
        transfer = model_run_create(
            study=study, train_on=ModelRun.TrainOn.BOTH, train_studies=others
        )
    except ModelingError as error:
        stdout.write(f"No demo transfer run: {' '.join(error.problems)}\n")
        return
    _report(transfer, study, stdout)


def _report(run: ModelRun, study: Study, stdout: TextIO) -> None:
    if run.is_finished:
        trained = ", ".join(entry["study"] for entry in run.trained_on) or study.slug
        stdout.write(
            f"Model run {run.pk} of {study.slug} (trained on {trained}): U-model "
            f"{run.evaluation.accuracy['csf_uniform'].correct}/{run.n_predictions} correct.\n"
        )
    else:
        stdout.write(f"The demo model run failed:\n{run.error}\n")


def _seed_demo_plan(*, study: Study, run: ModelRun, stdout: TextIO) -> None:
    """Plan from the demo run, unless the study already has a plan."""
    if StudyPlan.objects.filter(study=study).exists():
        return
    try:
        plan = plan_create(study=study, run=run, note=DEMO_PLAN_NOTE, **DEMO_PLAN)
    except ModelingError as error:
        stdout.write(f"No demo plan: {' '.join(error.problems)}\n")
        return
    stdout.write(f"Plan {plan.pk} of {study.slug} ({plan.duration_ms} ms): {plan.answer}\n")
