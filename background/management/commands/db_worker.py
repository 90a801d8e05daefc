"""Run the background tasks of the database queue: model runs, plans."""

import signal

from django.core.management.base import BaseCommand
from django.db import close_old_connections, connection
from django_tasks import DEFAULT_TASK_QUEUE_NAME
from django_tasks.utils import get_random_id

from background.worker import tasks_work


class Command(BaseCommand):
    help = (
        "Run the tasks queued in the database (model runs, study plans) until stopped. "
        "Several workers may run at once, on one machine or several sharing the database."
    )

    def add_arguments(self, parser):
        parser.add_argument(
            "--queue-name",
            action="append",
            dest="queue_names",
            help=f"A queue to take tasks from (default {DEFAULT_TASK_QUEUE_NAME!r}); repeatable.",
        )
        parser.add_argument(
            "--interval", type=float, default=1.0, help="Seconds between looks at an empty queue."
        )
        parser.add_argument("--batch", action="store_true", help="Stop once the queue is empty.")
        parser.add_argument("--worker-id", default="", help="Name this worker (default random).")

    def handle(self, *args, queue_names, interval, batch, worker_id, **options):
        stopping = []

        def stop_after_current(signum, frame):
            # A task already running is finished and stored before the worker stops.
            stopping.append(signum)

        signal.signal(signal.SIGTERM, stop_after_current)
        signal.signal(signal.SIGINT, stop_after_current)
        worker_id = worker_id or get_random_id()
        queues = tuple(queue_names or [DEFAULT_TASK_QUEUE_NAME])
        self.stdout.write(f"Worker {worker_id} takes tasks from {', '.join(queues)}.")

        def stop() -> bool:
            # As between requests: a long-lived worker drops broken or expired connections (one
            # run inside a transaction, as in a test, keeps the connection that holds it).
            if not connection.in_atomic_block:
                close_old_connections()
            return bool(stopping)

        done = tasks_work(
            worker_id=worker_id, queue_names=queues, interval=interval, batch=batch, stop=stop
        )
        self.stdout.write(f"Worker {worker_id} stops after {done} task(s).")
