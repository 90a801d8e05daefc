"""A real worker process on PostgreSQL: it outlives its lost connections, and a killed one's run is retried."""

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from django.db import connection
from django_tasks_db.models import DBTaskResult

from modeling.models import ModelRun
from modeling.services import computations
from modeling.services.runs import model_run_enqueue

ROOT = Path(__file__).resolve().parent.parent.parent

pytestmark = [
    pytest.mark.postgres,
    pytest.mark.skipif(
        connection.vendor != "postgresql",
        reason="Ends the test database's connections with pg_terminate_backend, which only "
        "PostgreSQL has. Run with DATABASE_URL=postgres://... to exercise this.",
    ),
    pytest.mark.django_db(transaction=True),
]


def _database_url() -> str:
    """Return the URL of the test database, for a process of its own."""
    db = connection.settings_dict
    password = f":{db['PASSWORD']}" if db["PASSWORD"] else ""
    return f"postgres://{db['USER']}{password}@{db['HOST']}:{db['PORT'] or 5432}/{db['NAME']}"


@pytest.fixture
def start_worker(database_tasks, settings, tmp_path):
    """Return a function starting `manage.py worker` on the test database; stop them all after."""
    settings.COMPUTATION_HEARTBEAT_SECONDS = 1
    environment = {
        **os.environ,
        "DJANGO_SETTINGS_MODULE": "tests.settings",
        "DATABASE_URL": _database_url(),
        "COMPUTATION_HEARTBEAT_SECONDS": "1",
        "MEDIA_ROOT": str(settings.MEDIA_ROOT),
    }
    started: list[subprocess.Popen] = []

    def start(name: str) -> subprocess.Popen:
        log = (tmp_path / f"{name}.log").open("w")
        command = ["manage.py", "worker", "--no-reload", "--no-startup-delay", "--interval", "0.1"]
        process = subprocess.Popen(
            [sys.executable, *command, "--worker-id", name],
            cwd=ROOT,
            env=environment,
            stdout=log,
            stderr=subprocess.STDOUT,
        )
        started.append(process)
        return process

    yield start
    for process in started:
        if process.poll() is None:
            process.kill()
        process.wait(timeout=30)


def _until(condition, *, timeout: float, what: str):
    """Wait until condition() is true (and return it), or fail saying what did not happen."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.1)
    pytest.fail(f"after {timeout} s: {what}")


def _terminate_every_other_connection() -> int:
    """End every connection to the test database but this one; return how many were ended."""
    with connection.cursor() as cursor:
        cursor.execute(
            "SELECT count(pg_terminate_backend(pid)) FROM pg_stat_activity "
            "WHERE datname = current_database() AND pid <> pg_backend_pid()"
        )
        return cursor.fetchone()[0]


def test_the_worker_outlives_its_lost_connections_and_drains_the_queue(
    start_worker, imported_study
):
    runs = [model_run_enqueue(study=imported_study, bootstrap=2000, alpha=a) for a in range(6)]
    worker = start_worker("survivor")
    _until(
        lambda: ModelRun.objects.filter(status="running").exists(),
        timeout=60,
        what="the worker took no run",
    )
    for _ in range(3):  # while it computes, and after each time it connected again
        _until(_terminate_every_other_connection, timeout=60, what="the worker did not reconnect")
        time.sleep(0.5)

    _until(
        lambda: not ModelRun.objects.filter(status__in=["queued", "running"]).exists(),
        timeout=120,
        what="the queue was not drained",
    )
    assert worker.poll() is None, "the worker exited"
    # A run whose computation the cut connection broke failed once its heartbeat stopped; the
    # next request for it queues it again, and the same worker computes it.
    for run in ModelRun.objects.filter(status="failed"):
        assert run.error_unexpected
        model_run_enqueue(study=imported_study, bootstrap=2000, alpha=run.alpha)
    _until(
        lambda: ModelRun.objects.filter(status="finished").count() == len(runs),
        timeout=120,
        what="not every run finished",
    )
    # No task is left waiting, nor shown running: one whose outcome was lost with the connection
    # is stored failed once the worker has connected again.
    _until(
        lambda: not DBTaskResult.objects.filter(status__in=["READY", "RUNNING"]).exists(),
        timeout=60,
        what="a task was left waiting or running",
    )
    assert worker.poll() is None


def test_a_run_whose_worker_was_killed_is_failed_after_missed_heartbeats_and_retried(
    start_worker, imported_study
):
    run = model_run_enqueue(study=imported_study, bootstrap=20000)
    killed = start_worker("killed")
    _until(
        lambda: ModelRun.objects.filter(pk=run.pk, status="running").exists(),
        timeout=60,
        what="the worker took no run",
    )
    os.kill(killed.pid, signal.SIGKILL)
    killed.wait(timeout=10)
    run.refresh_from_db()
    assert run.status == "running" and run.worker == f"{socket.gethostname()}:{killed.pid}"
    # Its heartbeat is fresh: nothing is failed yet (four missed beats of 1 s are needed).
    assert computations.computations_stalled_fail() == 0

    # A worker that is alive notices, without any request, and the page then says so.
    survivor = start_worker("survivor")
    _until(
        lambda: ModelRun.objects.filter(pk=run.pk, status="failed").exists(),
        timeout=15,
        what="the killed worker's run was not failed",
    )
    run.refresh_from_db()
    assert run.error_unexpected and run.error == (
        "The run was left unfinished: its worker stopped while computing it. "
        "Start it again to retry."
    )
    again = model_run_enqueue(study=imported_study, bootstrap=20000)
    assert (again.pk, again.status) == (run.pk, "queued")
    _until(
        lambda: ModelRun.objects.filter(pk=run.pk, status="finished").exists(),
        timeout=120,
        what="the retried run did not finish",
    )
    run.refresh_from_db()
    assert run.worker == f"{socket.gethostname()}:{survivor.pid}"
