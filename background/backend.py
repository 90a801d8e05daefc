"""A django-tasks backend that keeps its queue in the project's database (no broker)."""

from django.db import transaction
from django.utils.module_loading import import_string
from django_tasks import TaskResult, TaskResultStatus
from django_tasks.backends.base import BaseTaskBackend
from django_tasks.base import Task, TaskError
from django_tasks.exceptions import TaskResultDoesNotExist
from django_tasks.signals import task_enqueued
from django_tasks.utils import get_random_id

from background.models import QueuedTask


class DatabaseBackend(BaseTaskBackend):
    """Store enqueued tasks as rows of QueuedTask; ``manage.py db_worker`` runs them.

    The row is written in the caller's transaction: a task enqueued with the data it works on
    is committed with that data or not at all, so a worker never sees one without the other.
    """

    supports_get_result = True
    supports_priority = True

    def enqueue(self, task: Task, args, kwargs) -> TaskResult:
        """Queue the task for a worker and return its (ready) result."""
        self.validate_task(task)
        with transaction.atomic():
            row = QueuedTask.objects.create(
                id=get_random_id(),
                task_path=task.module_path,
                queue_name=task.queue_name,
                priority=task.priority,
                args=list(args),
                kwargs=dict(kwargs),
            )
        result = task_result(row, backend=self.alias)
        task_enqueued.send(type(self), task_result=result)
        return result

    def get_result(self, result_id: str) -> TaskResult:
        """Return the result of task result_id as the queue holds it now."""
        row = QueuedTask.objects.filter(pk=result_id).first()
        if row is None:
            raise TaskResultDoesNotExist(result_id)
        return task_result(row, backend=self.alias)


def task_result(row: QueuedTask, *, backend: str) -> TaskResult:
    """Return the django-tasks result a queue row stands for."""
    result = TaskResult(
        task=import_string(row.task_path),
        id=row.id,
        status=TaskResultStatus(row.status),
        enqueued_at=row.enqueued_at,
        started_at=row.started_at,
        finished_at=row.finished_at,
        last_attempted_at=row.started_at,
        args=row.args,
        kwargs=row.kwargs,
        backend=backend,
        errors=(
            [TaskError(exception_class_path=row.exception_class_path, traceback=row.traceback)]
            if row.exception_class_path
            else []
        ),
        worker_ids=[row.worker_id] if row.worker_id else [],
    )
    if row.status == TaskResultStatus.SUCCESSFUL:
        object.__setattr__(result, "_return_value", row.return_value)
    return result
