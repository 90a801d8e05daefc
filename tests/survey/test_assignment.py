"""Condition assignment: fewest valid completions plus live reservations, seeded tie-breaks."""

from collections import Counter
from datetime import timedelta

import pytest
from django.utils import timezone

from survey.entry import Entry
from survey.models import Cell, Participant, State
from survey.selectors.dashboard import cell_loads
from survey.services.cells import cells_sync
from survey.services.participants import participant_join
from tests.survey.factories import SurveySettingsFactory

pytestmark = pytest.mark.django_db


def join(study, n: int, **entry):
    return [
        participant_join(
            study=study,
            entry=Entry(platform="direct", **entry),
            token=f"t{i}-{study.pk}-{n}-{entry}",
        )
        for i in range(n)
    ]


def test_demo_study_has_sixteen_cells_with_audio_durations(demo_study):
    cells = cells_sync(study=demo_study)
    assert len(cells) == 16
    assert sorted({(c.monologue.slug, c.prefix) for c in cells})[:2] == [("m1", 1), ("m1", 2)]
    by_key = {(c.monologue.slug, c.prefix): c for c in cells}
    # Prefix durations add up: m1 prefix 2 = utterance 1 + utterance 2 (2.81 s + 3.31 s).
    assert by_key[("m1", 2)].audio_seconds == pytest.approx(6.12, abs=0.01)


def test_counterbalanced_question_order_doubles_the_cells(demo_study):
    SurveySettingsFactory(study=demo_study, counterbalance_order=True)
    cells = cells_sync(study=demo_study)
    assert len(cells) == 32
    participants = join(demo_study, 32)
    assert {p.question_order for p in participants} == {"q1-first", "q2-first"}
    assert all(p.question_order == p.cell.question_order for p in participants)


def test_sequential_arrivals_fill_every_cell_once_before_any_twice(demo_study):
    participants = join(demo_study, 40)
    counts = Counter(p.cell_id for p in participants)
    assert len(counts) == 16
    assert max(counts.values()) - min(counts.values()) <= 1


def test_valid_completions_count_and_failed_attention_does_not(demo_study):
    cells = cells_sync(study=demo_study)
    first = cells[0]
    Participant.objects.create(
        study=demo_study,
        token="done",
        platform="direct",
        state=State.COMPLETED,
        cell=first,
        attention_passed=True,
        completion_code="GVDONE",
    )
    failed = Participant.objects.create(
        study=demo_study,
        token="failed",
        platform="direct",
        state=State.COMPLETED,
        cell=cells[1],
        attention_passed=False,
        completion_code="GVFAIL",
    )
    loads = cell_loads(study=demo_study, now=timezone.now())
    assert loads == {first.pk: 1}
    assert failed.cell_id not in loads
    newcomers = join(demo_study, 15)
    assert first.pk not in {p.cell_id for p in newcomers}


def test_expired_reservations_free_the_slot_but_may_still_finish(demo_study):
    participants = join(demo_study, 16)
    Participant.objects.filter(pk=participants[0].pk).update(
        reserved_until=timezone.now() - timedelta(minutes=1)
    )
    newcomer = participant_join(
        study=demo_study, entry=Entry(platform="direct"), token="late-newcomer"
    )
    assert newcomer.cell_id == participants[0].cell_id
    # The expired participant keeps the cell and counts once they complete.
    Participant.objects.filter(pk=participants[0].pk).update(
        state=State.COMPLETED, attention_passed=True, completion_code="GVLATE"
    )
    loads = cell_loads(study=demo_study, now=timezone.now())
    assert loads[participants[0].cell_id] == 2


def test_test_runs_do_not_count(demo_study):
    tests = join(demo_study, 3, is_test=True)
    assert cell_loads(study=demo_study, now=timezone.now()) == {}
    assert all(p.is_test for p in tests)


def test_tie_break_is_reproducible_from_study_and_participant(demo_study):
    a = participant_join(study=demo_study, entry=Entry(platform="direct"), token="same-a")
    chosen = a.cell_id
    Participant.objects.all().delete()
    # With the same primary key again the seeded draw picks the same cell.
    b = Participant(study=demo_study, pk=a.pk)
    from survey.selectors.participants import participant_seed

    assert participant_seed(a, "cell") == participant_seed(b, "cell")
    assert Cell.objects.filter(pk=chosen).exists()
