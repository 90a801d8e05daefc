"""Launching or closing a study from several tabs at once moves it exactly once."""

import threading

import pytest
from django.db import connection, connections

from studies.lifecycle import LifecycleRefused, study_close, study_launch
from studies.models import Study
from tests.studies.builder_material import clean_study

THREADS = 8

pytestmark = [
    pytest.mark.postgres,
    pytest.mark.skipif(
        connection.vendor != "postgresql",
        reason="Row locks (SELECT ... FOR UPDATE) are only meaningful on PostgreSQL; SQLite "
        "serialises every writer. Run with DATABASE_URL=postgres://... to exercise this.",
    ),
]


def at_once(service, study) -> tuple[int, list[str], list[BaseException]]:
    """Run service on study in THREADS threads released together; count successes and refusals."""
    barrier = threading.Barrier(THREADS)
    done: list[int] = []
    refused: list[str] = []
    errors: list[BaseException] = []

    def click() -> None:
        try:
            barrier.wait()
            # Each thread holds its own stale copy, as each browser tab does.
            service(study=Study.objects.get(pk=study.pk))
            done.append(1)
        except LifecycleRefused as refusal:
            refused.extend(refusal.problems)
        except BaseException as error:
            errors.append(error)
        finally:
            connections.close_all()

    threads = [threading.Thread(target=click) for _ in range(THREADS)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return len(done), refused, errors


@pytest.mark.django_db(transaction=True)
def test_simultaneous_launches_launch_once():
    study = clean_study()
    done, refused, errors = at_once(study_launch, study)
    assert errors == []
    assert done == 1
    assert refused == ["The study is live already."] * (THREADS - 1)
    assert list(study.changes.values_list("what", flat=True)) == ["Launched the study."]


@pytest.mark.django_db(transaction=True)
def test_simultaneous_closes_close_once():
    study = clean_study(status="live")
    done, refused, errors = at_once(study_close, study)
    assert errors == []
    assert done == 1
    assert refused == ["Only a live study can be closed."] * (THREADS - 1)
    assert Study.objects.get(pk=study.pk).status == Study.CLOSED
    assert study.changes.count() == 1
