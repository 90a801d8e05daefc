"""Balance of the condition assignment when many participants consent in the same instant."""

import threading
from collections import Counter

import pytest
from django.db import connection, connections

from survey.models import Participant
from survey.services import Entry, cells_sync, participant_join

THREADS = 40
PER_THREAD = 5

pytestmark = [
    pytest.mark.postgres,
    pytest.mark.skipif(
        connection.vendor != "postgresql",
        reason="Row locks (SELECT ... FOR UPDATE) are only meaningful on PostgreSQL; SQLite "
        "serialises every writer. Run with DATABASE_URL=postgres://... to exercise this.",
    ),
]


@pytest.mark.django_db(transaction=True)
def test_two_hundred_simultaneous_consents_stay_balanced(demo_study):
    cells_sync(study=demo_study)
    barrier = threading.Barrier(THREADS)
    errors: list[BaseException] = []

    def arrive(thread: int) -> None:
        try:
            barrier.wait()
            for i in range(PER_THREAD):
                participant_join(
                    study=demo_study,
                    entry=Entry(platform="prolific", worker_id=f"w{thread}-{i}"),
                    token=f"token-{thread}-{i}",
                )
        except BaseException as error:
            errors.append(error)
        finally:
            connections.close_all()

    threads = [threading.Thread(target=arrive, args=(t,)) for t in range(THREADS)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == []
    participants = list(Participant.objects.filter(study=demo_study))
    assert len(participants) == THREADS * PER_THREAD
    assert len({p.worker_id for p in participants}) == THREADS * PER_THREAD
    counts = Counter(p.cell_id for p in participants)
    assert len(counts) == 16
    # 200 over 16 cells: every cell gets 12 or 13, never one more than another.
    assert max(counts.values()) - min(counts.values()) <= 1, counts


@pytest.mark.django_db(transaction=True)
def test_the_same_worker_twice_at_once_gets_one_participation(demo_study):
    cells_sync(study=demo_study)
    barrier = threading.Barrier(8)
    results: list[int] = []
    errors: list[BaseException] = []

    def arrive(i: int) -> None:
        try:
            barrier.wait()
            participant = participant_join(
                study=demo_study,
                entry=Entry(
                    platform="mturk", worker_id="SAMEWORKER", assignment_id="A", hit_id="H"
                ),
                token=f"tab-{i}",
            )
            results.append(participant.pk)
        except BaseException as error:
            errors.append(error)
        finally:
            connections.close_all()

    threads = [threading.Thread(target=arrive, args=(i,)) for i in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == []
    assert Participant.objects.filter(worker_id="SAMEWORKER").count() == 1
    assert len(set(results)) == 1
