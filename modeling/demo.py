"""Demo data of modeling: one finished model run of the demo study."""

from typing import TextIO

from modeling.models import ModelRun
from modeling.services import ModelingError, model_run_create
from studies.models import Study


def seed_demo(*, study: Study, stdout: TextIO) -> None:
    """Evaluate the demo study once with the default parameters, unless it already has a run."""
    if ModelRun.objects.filter(study=study, status=ModelRun.Status.FINISHED).exists():
        stdout.write(f"The demo study {study.slug} already has a model run.\n")
        return
    try:
        run = model_run_create(study=study)
    except ModelingError as error:
        stdout.write(f"No demo model run: {' '.join(error.problems)}\n")
        return
    if run.is_finished:
        stdout.write(
            f"Model run {run.pk} of {study.slug}: U-model "
            f"{run.evaluation['accuracy']['csf_uniform']['correct']}/{run.n_predictions} correct.\n"
        )
    else:
        stdout.write(f"The demo model run failed:\n{run.error}\n")
