"""What every background computation shares: its claim, progress, status answer and staleness."""

import math
import time
from collections.abc import Callable
from datetime import timedelta

from django.db.models import Q
from django.utils import timezone

from studies.models import Computation

# A queued computation that no worker has taken after this long says how to start one.
WORKER_HINT_AFTER = timedelta(seconds=10)
WORKER_START = (
    "make run starts one; otherwise start python manage.py db_worker (in a deployment, as a "
    "process of its own)."
)
# Progress is written at most this often (seconds) within a stage.
PROGRESS_INTERVAL = 0.25
# A running computation reports progress at least this often (every fold, every 100 bootstrap
# replicates, every import stage); one silent for longer lost its worker.
STALLED_AFTER = timedelta(minutes=10)
STALLED_WHY = (
    f"made no progress for {round(STALLED_AFTER.total_seconds() / 60)} minutes: its worker "
    "was stopped while computing it."
)


def stalled() -> Q:
    """Return the filter of computations left running without progress for STALLED_AFTER."""
    return Q(status=Computation.Status.RUNNING) & (
        Q(progress_at__lt=timezone.now() - STALLED_AFTER) | Q(progress_at__isnull=True)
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


def computation_claim(model: type[Computation], pk: int) -> bool:
    """Mark queued row pk of model running; return False if it was not queued (taken, or done)."""
    return bool(
        model.objects.filter(pk=pk, status=Computation.Status.QUEUED).update(
            status=Computation.Status.RUNNING, progress_stage="starting", progress_at=timezone.now()
        )
    )
