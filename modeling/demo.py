"""Demo data of modeling: one finished model run of the demo study, and a plan from it."""

from typing import TextIO

from modeling.models import ModelRun, StudyPlan
from modeling.services import ModelingError, model_run_create, plan_create
from studies.models import Study

# Small enough that seeding stays quick; the plan page simulates fuller grids.
DEMO_PLAN = {"grid": (2, 4, 8, 16), "replicates": 25}
DEMO_PLAN_NOTE = (
    "The demo's plan is deliberately small (4 sizes, 25 replicates each) so that seeding the demo "
    "stays fast; simulate a fuller one from the form on the plans page."
)


def seed_demo(*, study: Study, stdout: TextIO) -> None:
    """Evaluate the demo study once with the default parameters and plan from that run."""
    run = ModelRun.objects.filter(study=study, status=ModelRun.Status.FINISHED).first()
    if run is not None:
        stdout.write(f"The demo study {study.slug} already has a model run.\n")
    else:
        try:
            run = model_run_create(study=study)
        except ModelingError as error:
            stdout.write(f"No demo model run: {' '.join(error.problems)}\n")
            return
        if not run.is_finished:
            stdout.write(f"The demo model run failed:\n{run.error}\n")
            return
        stdout.write(
            f"Model run {run.pk} of {study.slug}: U-model "
            f"{run.evaluation['accuracy']['csf_uniform']['correct']}/{run.n_predictions} correct.\n"
        )
    _seed_demo_plan(study=study, run=run, stdout=stdout)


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
