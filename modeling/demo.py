"""Demo data of modeling: a finished model run of each demo study, and one trained on the other."""

from typing import TextIO

from modeling.models import ModelRun
from modeling.services import ModelingError, model_run_create
from studies.models import Study

# The second demo study is also tested with tables trained on the first (a one-click try of
# train-on-one, test-on-the-other), beside its own leave-one-out models.
TRANSFER_DEMOS = {"tea-kitchen": ("ofai-tube",)}


def seed_demo(*, study: Study, stdout: TextIO) -> None:
    """Evaluate a demo study once with the default parameters, unless it already has a run."""
    if ModelRun.objects.filter(study=study, status=ModelRun.Status.FINISHED).exists():
        stdout.write(f"The demo study {study.slug} already has a model run.\n")
        return
    try:
        run = model_run_create(study=study)
    except ModelingError as error:
        stdout.write(f"No demo model run: {' '.join(error.problems)}\n")
        return
    _report(run, study, stdout)
    others = list(Study.objects.filter(slug__in=TRANSFER_DEMOS.get(study.slug, ())))
    if run.is_finished and others:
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
            f"{run.evaluation['accuracy']['csf_uniform']['correct']}/{run.n_predictions} correct.\n"
        )
    else:
        stdout.write(f"The demo model run failed:\n{run.error}\n")
