"""The database backend of django-tasks: enqueue, the worker's claim and run, results."""

import pytest
from django_tasks import TaskResultStatus, default_task_backend
from django_tasks.exceptions import TaskResultDoesNotExist

from background.models import QueuedTask
from background.worker import task_claim, task_run, tasks_work
from tests.background import tasks

pytestmark = pytest.mark.django_db


@pytest.fixture(autouse=True)
def _queue(database_tasks):
    tasks.CALLS.clear()


def test_an_enqueued_task_waits_for_a_worker_and_its_result_is_kept():
    result = tasks.record.enqueue(7)
    assert result.status == TaskResultStatus.READY and tasks.CALLS == []
    assert QueuedTask.objects.get().task_path == "tests.background.tasks.record"
    assert tasks_work(worker_id="w1", batch=True) == 1
    done = default_task_backend.get_result(result.id)
    assert (done.status, done.return_value, done.worker_ids) == ("SUCCESSFUL", 49, ["w1"])
    assert done.started_at <= done.finished_at
    assert [n for n, _ in tasks.CALLS] == [7]


def test_a_failing_task_is_stored_failed_with_its_exception_and_the_worker_goes_on():
    failing = tasks.fail.enqueue("no such study")
    fine = tasks.record.enqueue(2)
    assert tasks_work(worker_id="w1", batch=True) == 2
    failed = default_task_backend.get_result(failing.id)
    assert failed.status == TaskResultStatus.FAILED
    assert failed.errors[0].exception_class is ValueError
    assert "no such study" in failed.errors[0].traceback
    assert default_task_backend.get_result(fine.id).return_value == 4


def test_tasks_run_by_priority_then_in_the_order_they_came():
    tasks.record.enqueue(1)
    tasks.record.using(priority=10).enqueue(2)
    tasks.record.enqueue(3)
    tasks_work(worker_id="w1", batch=True)
    assert [n for n, _ in tasks.CALLS] == [2, 1, 3]


def test_a_claimed_task_is_not_claimed_again_and_an_empty_queue_gives_none():
    tasks.record.enqueue(1)
    row = task_claim(worker_id="w1")
    assert row is not None and task_claim(worker_id="w2") is None
    task_run(row=row)
    assert task_claim(worker_id="w2") is None
    assert QueuedTask.objects.get().worker_id == "w1"


def test_an_unknown_result_is_refused():
    with pytest.raises(TaskResultDoesNotExist):
        default_task_backend.get_result("no-such-task")


def test_only_the_queues_a_worker_serves_are_taken(settings):
    settings.TASKS = {
        "default": {
            "BACKEND": "background.backend.DatabaseBackend",
            "QUEUES": ["default", "imports"],
        }
    }
    tasks.record.using(queue_name="imports").enqueue(5)
    assert tasks_work(worker_id="w1", batch=True) == 0
    assert tasks_work(worker_id="w1", queue_names=("imports",), batch=True) == 1
