"""Two workers on one queue, as a deployment may run them: every task is run exactly once."""

import threading

import pytest
from django.db import connection, connections
from django_tasks_db.models import DBTaskResult

from tests.background import tasks
from tests.worker import queue_worker

pytestmark = [
    pytest.mark.postgres,
    pytest.mark.skipif(
        connection.vendor != "postgresql",
        reason="Row locks (SELECT ... FOR UPDATE SKIP LOCKED) are only meaningful on PostgreSQL; "
        "SQLite serialises every writer. Run with DATABASE_URL=postgres://... to exercise this.",
    ),
]


def _at_once(work, n: int = 2) -> list:
    """Run work(k) in n threads released together by a barrier; return their results."""
    barrier = threading.Barrier(n)
    results, errors = [None] * n, []

    def run(k: int) -> None:
        try:
            barrier.wait()
            results[k] = work(k)
        except BaseException as error:
            errors.append(error)
        finally:
            connections.close_all()

    threads = [threading.Thread(target=run, args=(k,), name=f"worker-{k}") for k in range(n)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == []
    return results


@pytest.mark.django_db(transaction=True)
def test_two_workers_share_a_queue_and_run_every_task_once(database_tasks):
    tasks.CALLS.clear()
    for n in range(30):
        tasks.record.enqueue(n)
    _at_once(lambda k: queue_worker(worker_id=f"w{k}").run())
    assert sorted(n for n, _ in tasks.CALLS) == list(range(30))
    assert set(DBTaskResult.objects.values_list("status", flat=True)) == {"SUCCESSFUL"}
    ran_by = DBTaskResult.objects.values_list("worker_ids", flat=True)
    assert all(ids in (["w0"], ["w1"]) for ids in ran_by)  # each task claimed once
