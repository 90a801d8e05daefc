"""Two workers on one queue: every task is run exactly once (PostgreSQL's row locks)."""

import threading

import pytest
from django.db import connection, connections

from background.models import QueuedTask
from background.worker import task_claim, tasks_work
from tests.background import tasks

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
def test_two_workers_claiming_the_same_task_at_once_get_it_once(database_tasks):
    tasks.record.enqueue(1)
    claims = _at_once(lambda k: task_claim(worker_id=f"w{k}"))
    taken = [c for c in claims if c is not None]
    assert len(taken) == 1
    assert QueuedTask.objects.get().worker_id == taken[0].worker_id


@pytest.mark.django_db(transaction=True)
def test_two_workers_share_a_queue_and_run_every_task_once(database_tasks):
    tasks.CALLS.clear()
    for n in range(30):
        tasks.record.enqueue(n)
    done = _at_once(lambda k: tasks_work(worker_id=f"w{k}", batch=True))
    assert sum(done) == 30
    assert sorted(n for n, _ in tasks.CALLS) == list(range(30))
    assert set(QueuedTask.objects.values_list("status", flat=True)) == {"SUCCESSFUL"}
