"""The queue of background tasks: one row per enqueued task, its state and its outcome."""

from django.db import models
from django.db.models import Q
from django_tasks import TaskResultStatus


class QueuedTask(models.Model):
    """A task enqueued through the database backend, waiting, running or done."""

    id = models.CharField(primary_key=True, max_length=64)
    task_path = models.CharField(max_length=255, help_text="Import path of the task.")
    queue_name = models.CharField(max_length=64, default="default")
    priority = models.SmallIntegerField(default=0)
    args = models.JSONField(default=list, blank=True)
    kwargs = models.JSONField(default=dict, blank=True)
    status = models.CharField(
        max_length=10, choices=TaskResultStatus.choices, default=TaskResultStatus.READY
    )
    enqueued_at = models.DateTimeField(auto_now_add=True)
    started_at = models.DateTimeField(null=True, blank=True)
    finished_at = models.DateTimeField(null=True, blank=True)
    worker_id = models.CharField(max_length=64, blank=True)
    return_value = models.JSONField(null=True, blank=True)
    exception_class_path = models.CharField(max_length=255, blank=True)
    traceback = models.TextField(blank=True)

    class Meta:
        ordering = ["-priority", "enqueued_at", "id"]
        indexes = [
            models.Index(
                fields=["queue_name", "-priority", "enqueued_at"],
                condition=Q(status="READY"),
                name="queued_task_ready",
            )
        ]
        constraints = [
            models.CheckConstraint(
                condition=Q(status__in=TaskResultStatus.values), name="queued_task_status_known"
            ),
            models.CheckConstraint(
                condition=Q(priority__gte=-100, priority__lte=100),
                name="queued_task_priority_in_range",
            ),
            models.CheckConstraint(
                condition=Q(status="READY") | ~Q(worker_id=""),
                name="queued_task_taken_has_worker",
            ),
        ]

    def __str__(self) -> str:
        return f"{self.task_path} ({self.status})"
