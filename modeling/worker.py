"""The background worker: django-tasks-db's, kept going when its database connection drops."""

import logging
import threading
import time
from uuid import UUID

from django.conf import settings
from django.db import DatabaseError, InterfaceError, OperationalError, connection, connections
from django_tasks_db.compat import TaskResultStatus
from django_tasks_db.management.commands import db_worker
from django_tasks_db.models import DBTaskResult

from modeling.services.computations import computations_stalled_fail
from studies.alignment import recordings_stalled_fail
from studies.import_jobs import import_jobs_stalled_fail
from survey.prolific.tasks import prolific_tasks_stalled_fail
from survey.services.retention import platform_ids_pseudonymise

# How a lost connection shows: the server ended it, restarts, or cannot be reached.
CONNECTION_LOST = (OperationalError, InterfaceError)
# Seconds before connecting again, doubled at each failure up to the last.
BACKOFF_FIRST = 1.0
BACKOFF_MAX = 30.0
# How often a long-running worker pseudonymises the platform ids past their studies' limits.
RETENTION_SECONDS = 3600.0

logger = logging.getLogger(__name__)


class Worker(db_worker.Worker):
    """db_worker's worker that outlives a lost database connection and fails stalled computations."""

    interrupted: UUID | None = None
    retention_at: float | None = None  # monotonic time of the last retention run

    def run(self) -> None:
        """Take and run tasks as db_worker does; on a lost connection, connect again and go on.

        A long-running worker (not --batch) also fails, every heartbeat interval, the runs,
        plans, imports, alignments and Prolific work whose own worker is gone, so that their pages
        say so, and every hour pseudonymises the platform ids past their studies' retention limits.
        """
        if not self.batch:
            threading.Thread(target=self._stalled_sweep, name="stalled-sweep", daemon=True).start()
        backoff = BACKOFF_FIRST
        while True:
            started = time.monotonic()
            try:
                self._interrupted_requeue()
                return super().run()
            except CONNECTION_LOST as error:
                if not self.running:
                    return None
                if time.monotonic() - started > BACKOFF_MAX:
                    backoff = BACKOFF_FIRST  # it worked for a while: a new outage starts over
                logger.warning(
                    "Worker %s lost its database connection (%s); connecting again in %g s",
                    self.worker_id,
                    str(error).strip() or type(error).__name__,
                    backoff,
                )
                connections.close_all()
                time.sleep(backoff)
                backoff = min(2 * backoff, BACKOFF_MAX)

    def run_task(self, db_task_result: DBTaskResult) -> None:
        """Run the task as db_worker does; if the connection was lost under it, note it for run()."""
        try:
            super().run_task(db_task_result)
        except CONNECTION_LOST:
            self.interrupted = db_task_result.pk
            raise

    def _interrupted_requeue(self) -> None:
        """Queue again the task whose connection was lost, once connected again.

        Otherwise it would show running for good, and a run it had not yet claimed would stay
        queued. Running it again is safe: each of the project's tasks computes its row only if
        it claims it (a row already claimed is left to its heartbeat).
        """
        if self.interrupted is None:
            return
        DBTaskResult.objects.filter(pk=self.interrupted, status=TaskResultStatus.RUNNING).update(
            status=TaskResultStatus.READY, started_at=None
        )
        logger.warning("Task id=%s queued again: its connection was lost", self.interrupted)
        self.interrupted = None

    def _retention_due(self) -> None:
        """Pseudonymise the platform ids that are due, at most once per RETENTION_SECONDS."""
        now = time.monotonic()
        if self.retention_at is not None and now - self.retention_at < RETENTION_SECONDS:
            return
        self.retention_at = now
        for done in platform_ids_pseudonymise():
            logger.info("%s: %d participation(s) pseudonymised", done.study, done.participants)

    def _stalled_sweep(self) -> None:
        while self.running:
            try:
                computations_stalled_fail()
                import_jobs_stalled_fail()
                recordings_stalled_fail()
                self._retention_due()
                prolific_tasks_stalled_fail()
            except DatabaseError as error:
                logger.warning(
                    "Worker %s: stalled computations not checked (%s)", self.worker_id, error
                )
            finally:
                # Held only while checking: an idle connection would keep the database in use.
                connection.close()
            time.sleep(settings.COMPUTATION_HEARTBEAT_SECONDS)
