"""A queue worker for the tests: the project's own, as `manage.py worker` runs it."""

from modeling.worker import Worker


def queue_worker(*, worker_id: str = "test-worker", batch: bool = True, interval: float = 0.0):
    """Return a worker of the default queue; with batch, run() returns once the queue is empty."""
    return Worker(
        queue_names=["default"],
        interval=interval,
        batch=batch,
        backend_name="default",
        startup_delay=False,
        max_tasks=None,
        worker_id=worker_id,
        excluded_queue_names=[],
    )
