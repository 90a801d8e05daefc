"""An erasure racing a live participant's steps on PostgreSQL: nothing of them is left behind."""

import threading
from functools import partial

import pytest
from django.db import connection, connections
from django.utils import timezone

from survey.entry import Entry
from survey.errors import StepError
from survey.models import Answer, DataAudit, Event, Participant, State
from survey.selectors.dashboard import cell_loads
from survey.services.answers import answer_record
from survey.services.cells import cells_sync
from survey.services.erasure import participants_erase
from survey.services.events import events_record
from survey.services.participants import (
    participant_join,
    participant_listened,
    participant_memorised,
)
from tests.factories import ResearcherFactory
from tests.survey.factories import backdate, prolific_codes

ROUNDS = 12

pytestmark = [
    pytest.mark.postgres,
    pytest.mark.skipif(
        connection.vendor != "postgresql",
        reason="Row locks (SELECT ... FOR UPDATE) are only meaningful on PostgreSQL; SQLite "
        "serialises every writer. Run with DATABASE_URL=postgres://... to exercise this.",
    ),
]


def _at_questions(study, worker_id: str) -> Participant:
    participant = participant_join(
        study=study, entry=Entry(platform="prolific", worker_id=worker_id), token=worker_id
    )
    Participant.objects.filter(pk=participant.pk).update(question_order="q1-first")
    backdate(participant)
    participant_memorised(participant=participant)
    backdate(participant)
    participant_listened(participant=participant)
    return participant


def _race(*actions) -> list[BaseException]:
    """Run the actions from as many connections at the same instant; return what they raised."""
    barrier = threading.Barrier(len(actions))
    raised: list[BaseException] = []

    def run(action) -> None:
        try:
            barrier.wait()
            action()
        except BaseException as error:
            raised.append(error)
        finally:
            connections.close_all()

    threads = [threading.Thread(target=run, args=(action,)) for action in actions]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return raised


@pytest.mark.django_db(transaction=True)
def test_an_erasure_racing_answers_and_event_batches_leaves_nothing_of_the_participant(
    demo_study,
):
    cells_sync(study=demo_study)
    prolific_codes(demo_study)
    researcher = ResearcherFactory()
    for round_ in range(ROUNDS):
        worker_id = f"racer-{round_}"
        participant = _at_questions(demo_study, worker_id)
        # Each connection holds the participant as its request read it, before the erasure.
        stale = [Participant.objects.select_related("study").get(pk=participant.pk) for _ in "ab"]
        click = [{"kind": "select", "question": "q1", "object": "tube-1", "t": 5.0}]
        raised = _race(
            partial(participants_erase, study=demo_study, platform_id=worker_id, user=researcher),
            partial(answer_record, participant=stale[0], question="q1", chosen=["tube-1"]),
            partial(events_record, participant=stale[1], events=click),
        )
        # The participant's posts may be refused (they were withdrawn), nothing else fails.
        assert all(isinstance(error, StepError) for error in raised), raised
        assert not Participant.objects.filter(pk=participant.pk).exists()
        assert not Answer.objects.filter(participant_id=participant.pk).exists()
        assert not Event.objects.filter(participant_id=participant.pk).exists()
    assert DataAudit.objects.filter(action=DataAudit.Action.ERASURE).count() == ROUNDS


@pytest.mark.django_db(transaction=True)
def test_an_erasure_racing_assignments_keeps_the_cell_counts_true(demo_study):
    cells_sync(study=demo_study)
    prolific_codes(demo_study)
    researcher = ResearcherFactory()
    holders = [
        participant_join(
            study=demo_study, entry=Entry(platform="prolific", worker_id=f"h{i}"), token=f"h{i}"
        )
        for i in range(8)
    ]
    raised = _race(
        *[
            (lambda i=i: participants_erase(study=demo_study, platform_id=f"h{i}", user=researcher))
            for i in range(0, 8, 2)
        ],
        *[
            (
                lambda i=i: participant_join(
                    study=demo_study,
                    entry=Entry(platform="prolific", worker_id=f"n{i}"),
                    token=f"n{i}",
                )
            )
            for i in range(8)
        ],
    )
    assert raised == []
    left = Participant.objects.filter(study=demo_study)
    assert left.count() == 12
    assert not left.filter(worker_id__in=[f"h{i}" for i in range(0, 8, 2)]).exists()
    assert all(p.state == State.MEMORISE for p in left)
    loads = cell_loads(study=demo_study, now=timezone.now())
    assert sum(loads.values()) == 12
    # 12 live reservations over 16 cells: no cell holds two while another holds none.
    assert max(loads.values()) == 1, loads
    assert len(holders) == 8
    assert DataAudit.objects.filter(action=DataAudit.Action.ERASURE).count() == 4
