"""What every background computation shares: its claim, progress, status answer and staleness."""

import logging
import math
import os
import socket
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from datetime import timedelta

from django.conf import settings
from django.db import DatabaseError, connection
from django.db.models import Q
from django.utils import timezone

from studies.models import Computation

# A queued computation that no worker has taken after this long says how to start one.
WORKER_HINT_AFTER = timedelta(seconds=10)
WORKER_START = (
    "make run starts one; otherwise start python manage.py worker (in a deployment, as a "
    "process of its own: deploy/givenness-worker.service)."
)
# Progress is written at most this often (seconds) within a stage.
PROGRESS_INTERVAL = 0.25
# A running computation without a heartbeat (one claimed before heartbeats were recorded)
# reports progress at least this often (every fold, every 100 bootstrap replicates, every import
# stage); one silent for longer lost its worker.
STALLED_AFTER = timedelta(minutes=10)
# A heartbeat older than this many beats means its process is gone.
HEARTBEATS_MISSED = 4
STALLED_WHY = "was left unfinished: its worker stopped while computing it."

logger = logging.getLogger(__name__)


def heartbeat_stale_after() -> timedelta:
    """Return how old a running computation's heartbeat may be before it counts as lost."""
    return timedelta(seconds=HEARTBEATS_MISSED * settings.COMPUTATION_HEARTBEAT_SECONDS)


def stalled() -> Q:
    """Return the filter of running computations whose worker is gone.

    Gone: its heartbeat is older than heartbeat_stale_after(), or, without a heartbeat, it made
    no progress for STALLED_AFTER.
    """
    now = timezone.now()
    silent = Q(progress_at__lt=now - STALLED_AFTER) | Q(progress_at__isnull=True)
    return Q(status=Computation.Status.RUNNING) & (
        Q(heartbeat_at__lt=now - heartbeat_stale_after()) | (Q(heartbeat_at__isnull=True) & silent)
    )


def computation_status(row: Computation, *, progress: str, hint: str, url: str) -> dict:
    """Return what a status endpoint and its waiting page show of row (hint: who computes it)."""
    # progress_at is when it was queued (again) until a worker takes it.
    queued_at = row.progress_at or row.created_at
    waiting = (
        row.status == Computation.Status.QUEUED and timezone.now() - queued_at > WORKER_HINT_AFTER
    )
    return {
        "id": row.pk,
        "status": row.status,
        "label": row.get_status_display(),
        "stage": row.progress_stage,
        "done": row.progress_done,
        "total": row.progress_total,
        "progress": progress,
        "updated_at": row.progress_at.isoformat() if row.progress_at else None,
        "hint": f"No worker has taken it yet. {hint} {WORKER_START}" if waiting else "",
        "url": url,
    }


def progress_writer(model: type[Computation], pk: int) -> Callable[[int, int, str], None]:
    """Return a progress callback storing (stage, done, total) on row pk of model.

    A row is written at most every PROGRESS_INTERVAL seconds (and at each stage's end), so a
    fast stage costs a handful of updates however many folds or replicates it has.
    """
    last = {"at": -math.inf, "stage": None}

    def report(done: int, total: int, stage: str) -> None:
        now = time.monotonic()
        if stage == last["stage"] and done < total and now - last["at"] < PROGRESS_INTERVAL:
            return
        last.update(at=now, stage=stage)
        model.objects.filter(pk=pk).update(
            progress_stage=stage[:40],
            progress_done=min(done, total),
            progress_total=total,
            progress_at=timezone.now(),
        )

    return report


def worker_name() -> str:
    """Return the name a computation records of the process computing it (host:pid)."""
    return f"{socket.gethostname()}:{os.getpid()}"[:100]


def computation_claim(model: type[Computation], pk: int) -> bool:
    """Mark queued row pk of model running; return False if it was not queued (taken, or done)."""
    now = timezone.now()
    return bool(
        model.objects.filter(pk=pk, status=Computation.Status.QUEUED).update(
            status=Computation.Status.RUNNING,
            progress_stage="starting",
            progress_at=now,
            worker=worker_name(),
            heartbeat_at=now,
        )
    )


@contextmanager
def computation_heartbeat(model: type[Computation], pk: int) -> Iterator[None]:
    """Refresh claimed row pk's heartbeat every COMPUTATION_HEARTBEAT_SECONDS while the block runs.

    The beats come from a thread of their own, so they go on within a long stage that reports
    no progress; they stop with the block, or with the process when it is killed.
    """
    stop = threading.Event()
    beating = threading.Thread(
        target=_beat, args=(model, pk, stop), name=f"heartbeat-{model.__name__}-{pk}", daemon=True
    )
    beating.start()
    try:
        yield
    finally:
        stop.set()


def _beat(model: type[Computation], pk: int, stop: threading.Event) -> None:
    try:
        while not stop.wait(settings.COMPUTATION_HEARTBEAT_SECONDS):
            try:
                model.objects.filter(pk=pk, status=Computation.Status.RUNNING).update(
                    heartbeat_at=timezone.now()
                )
            except DatabaseError as error:
                # A lost connection (the database restarted, or ended it): the next beat opens
                # another; the row counts as lost only when beats are missed for a minute.
                logger.warning("%s #%s: heartbeat not written (%s)", model.__name__, pk, error)
                connection.close()
    finally:
        connection.close()
