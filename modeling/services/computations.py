"""What runs and plans share as background computations: queueing, failing, unexpected errors."""

import logging

from django.db import transaction
from django_tasks.base import Task

from modeling.models import ModelRun, StudyPlan
from studies.computations import (
    STALLED_WHY,
    stalled,
)

logger = logging.getLogger(__name__)


@transaction.atomic
def computations_stalled_fail() -> int:
    """Mark failed every run and plan left running by a worker that is gone (see stalled).

    A failed run is retried by the next request for it, as after any unexpected error.
    Returns how many rows were marked.
    """
    why = f"{STALLED_WHY} Start it again to retry."
    failed = ModelRun.Status.FAILED
    runs = ModelRun.objects.filter(stalled()).update(
        status=failed, error=f"The run {why}", error_unexpected=True
    )
    return runs + StudyPlan.objects.filter(stalled()).update(status=failed, error=f"The plan {why}")


def _task_enqueue(queued_task: Task, row: ModelRun | StudyPlan) -> None:
    """Queue the task computing row and note its id on the row, in the caller's transaction."""
    result = queued_task.enqueue(row.pk)
    type(row).objects.filter(pk=row.pk).update(task_id=result.id)


def _unexpected(error: Exception, what: str) -> str:
    """Log an unexpected failure and return the plain message stored with the row."""
    logger.exception("%s stopped with an unexpected error", what)
    return (
        f"{what} stopped with an unexpected error ({type(error).__name__}: {error}); the "
        "server's log has the details. Start it again to retry."
    )
