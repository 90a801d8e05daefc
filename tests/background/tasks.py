"""Tasks the queue's tests enqueue: one that records each call, one that fails."""

import threading

from django_tasks import task

CALLS: list[tuple[int, str]] = []
_LOCK = threading.Lock()


@task()
def record(n: int) -> int:
    """Note that task n ran, in which thread, and return its square."""
    with _LOCK:
        CALLS.append((n, threading.current_thread().name))
    return n * n


@task()
def fail(message: str) -> None:
    """Raise ValueError(message)."""
    raise ValueError(message)
