"""The worker's side of the queue: claim the next ready task, run it, store its outcome."""

import logging
import time

from django.db import connection, transaction
from django.utils import timezone
from django.utils.module_loading import import_string
from django_tasks import DEFAULT_TASK_QUEUE_NAME, TaskResultStatus
from django_tasks.signals import task_finished, task_started
from django_tasks.utils import get_exception_traceback, get_module_path, normalize_json

from background.backend import DatabaseBackend, task_result
from background.models import QueuedTask

logger = logging.getLogger(__name__)


def task_claim(
    *, worker_id: str, queue_names: tuple[str, ...] = (DEFAULT_TASK_QUEUE_NAME,)
) -> QueuedTask | None:
    """Mark the next ready task running for worker_id and return it, or None if none is ready.

    Several workers may run: PostgreSQL hands each a different row (rows locked by another
    worker are skipped), and the guarded update makes a claim atomic on SQLite too.
    """
    ready = QueuedTask.objects.filter(status=TaskResultStatus.READY, queue_name__in=queue_names)
    with transaction.atomic():
        if connection.features.has_select_for_update_skip_locked:
            ready = ready.select_for_update(skip_locked=True)
        row = ready.order_by("-priority", "enqueued_at", "id").first()
        if row is None:
            return None
        now = timezone.now()
        taken = QueuedTask.objects.filter(pk=row.pk, status=TaskResultStatus.READY).update(
            status=TaskResultStatus.RUNNING, started_at=now, worker_id=worker_id
        )
    if not taken:
        return None
    row.status, row.started_at, row.worker_id = TaskResultStatus.RUNNING, now, worker_id
    return row


def task_run(*, row: QueuedTask, backend: str = "default") -> QueuedTask:
    """Run a claimed task outside any transaction and store whether it succeeded."""
    task_started.send(DatabaseBackend, task_result=task_result(row, backend=backend))
    fields: dict = {}
    try:
        task = import_string(row.task_path)
        value = task.call(*row.args, **row.kwargs)
        fields = {"status": TaskResultStatus.SUCCESSFUL, "return_value": normalize_json(value)}
    except KeyboardInterrupt:
        raise
    except BaseException as error:  # a task's failure is stored, never the worker's end
        fields = {
            "status": TaskResultStatus.FAILED,
            "exception_class_path": get_module_path(type(error)),
            "traceback": get_exception_traceback(error),
        }
    fields["finished_at"] = timezone.now()
    QueuedTask.objects.filter(pk=row.pk).update(**fields)
    for name, value in fields.items():
        setattr(row, name, value)
    task_finished.send(DatabaseBackend, task_result=task_result(row, backend=backend))
    return row


def tasks_work(
    *,
    worker_id: str,
    queue_names: tuple[str, ...] = (DEFAULT_TASK_QUEUE_NAME,),
    interval: float = 1.0,
    batch: bool = False,
    stop=None,
) -> int:
    """Run ready tasks one after another; return how many ran.

    Polls every ``interval`` seconds while the queue is empty; with ``batch`` it returns as
    soon as the queue is empty, and it returns when ``stop()`` becomes true.
    """
    done = 0
    while stop is None or not stop():
        row = task_claim(worker_id=worker_id, queue_names=queue_names)
        if row is None:
            if batch:
                break
            time.sleep(interval)
            continue
        task_run(row=row)
        done += 1
    return done
