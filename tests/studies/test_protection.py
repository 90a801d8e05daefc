"""Material protection: edits that would corrupt collected data are refused with a reason."""

import pytest
from django.utils import timezone

from annotator.models import Adjudication, Mention, Submission
from studies.protection import (
    MaterialProtected,
    material_change_record,
    material_check,
    register_guard,
)
from studies.readiness import study_readiness
from survey.models import Answer, Cell, Participant
from tests.factories import AnnotatorFactory, ResearcherFactory
from tests.studies.builder_material import clean_study

pytestmark = pytest.mark.django_db

HINT = "duplicate the study"


@pytest.fixture
def study():
    return clean_study()


def participant(study, monologue, *, is_test=False, answered=False):
    n = Participant.objects.count() + 1
    cell, _ = Cell.objects.get_or_create(study=study, monologue=monologue, prefix=1)
    p = Participant.objects.create(
        study=study,
        token=f"token-{n}",
        platform=Participant.Platform.DIRECT,
        state="questions",
        cell=cell,
        is_test=is_test,
    )
    if answered:
        Answer.objects.create(
            participant=p, question="q1", chosen=["ball"], answered_at=timezone.now()
        )
    return p


def mention(utterance, *objects):
    m = Mention.objects.create(
        annotator=AnnotatorFactory(), utterance=utterance, start=0, end=4, text="Take"
    )
    m.objects_linked.set(objects)
    return m


def refusal(study, change, target) -> str:
    with pytest.raises(MaterialProtected) as caught:
        material_check(study=study, change=change, target=target)
    assert len(caught.value.problems) == 1, caught.value.problems
    message = caught.value.problems[0]
    assert HINT in message
    return message


def allowed(study, change, target) -> None:
    material_check(study=study, change=change, target=target)


CHANGES = [
    "utterance_text",
    "utterance_audio",
    "monologue_recording",
    "utterance_delete",
    "monologue_delete",
    "monologue_length",
    "utterance_order",
    "object_delete",
    "object_reslug",
]


@pytest.mark.parametrize("change", CHANGES)
def test_material_without_data_may_change(study, change):
    target = {
        "utterance_text": lambda: study.monologues.first().utterances.first(),
        "utterance_audio": lambda: study.monologues.first().utterances.first(),
        "monologue_recording": lambda: study.monologues.first(),
        "utterance_delete": lambda: study.monologues.first().utterances.first(),
        "monologue_delete": lambda: study.monologues.first(),
        "monologue_length": lambda: study.monologues.first(),
        "utterance_order": lambda: study.monologues.first(),
        "object_delete": lambda: study.scene_objects.first(),
        "object_reslug": lambda: study.scene_objects.first(),
    }[change]()
    allowed(study, change, target)


def test_an_unknown_change_is_a_programming_error(study):
    with pytest.raises(ValueError, match="Unknown material change"):
        material_check(study=study, change="colour", target=None)


def test_the_text_of_an_utterance_with_mentions_cannot_change(study):
    utterance = study.monologues.get(slug="m1").utterances.get(order=1)
    other = study.monologues.get(slug="m1").utterances.get(order=2)
    mention(utterance)
    message = refusal(study, "utterance_text", utterance)
    assert message.startswith("The text of utterance 1 of Monologue 1 cannot change: 1 mention")
    allowed(study, "utterance_text", other)
    assert Mention.objects.get().text == "Take"


def test_an_utterance_with_mentions_or_gold_cannot_be_deleted(study):
    first, second = study.monologues.get(slug="m1").utterances.order_by("order")
    mention(first)
    assert refusal(study, "utterance_delete", first).startswith(
        "Utterance 1 of Monologue 1 cannot be deleted: it has 1 mention"
    )
    Adjudication.objects.create(
        utterance=second, scene_object=study.scene_objects.first(), status="M"
    )
    assert "adjudicated statuses" in refusal(study, "utterance_delete", second)


def test_an_utterance_of_a_monologue_participants_heard_cannot_be_deleted(study):
    monologue = study.monologues.get(slug="m2")
    participant(study, monologue)
    message = refusal(study, "utterance_delete", monologue.utterances.get(order=2))
    assert message.startswith(
        "Utterance 2 of Monologue 2 cannot be deleted: 1 participant was assigned a prefix"
    )


def test_the_audio_of_an_utterance_participants_heard_cannot_change(study):
    monologue = study.monologues.get(slug="m2")
    first, second = monologue.utterances.order_by("order")[:2]
    participant(study, monologue, is_test=True)
    allowed(study, "utterance_audio", first)
    participant(study, monologue)  # heard the prefix of utterance 1 only
    message = refusal(study, "utterance_audio", first)
    assert message.startswith(
        "The audio of utterance 1 of Monologue 2 cannot change: 1 participant heard it"
    )
    allowed(study, "utterance_audio", second)


def test_the_recording_of_a_monologue_participants_heard_cannot_change(study):
    monologue = study.monologues.get(slug="m2")
    participant(study, monologue, is_test=True)
    allowed(study, "monologue_recording", monologue)
    participant(study, monologue)
    message = refusal(study, "monologue_recording", monologue)
    assert message.startswith(
        "The recording of Monologue 2 cannot change: 1 participant heard it before answering."
    )
    allowed(study, "monologue_recording", study.monologues.get(slug="m1"))


def test_a_monologue_with_mentions_submissions_or_participants_cannot_be_deleted(study):
    m1, m2 = study.monologues.order_by("order")
    mention(m1.utterances.first())
    assert refusal(study, "monologue_delete", m1).startswith(
        "Monologue Monologue 1 cannot be deleted: it has 1 mention"
    )
    Submission.objects.create(annotator=AnnotatorFactory(), monologue=m2)
    assert "annotators' submissions" in refusal(study, "monologue_delete", m2)


def test_a_monologue_with_participants_cannot_be_deleted(study):
    monologue = study.monologues.get(slug="m1")
    participant(study, monologue)
    participant(study, monologue)
    assert refusal(study, "monologue_delete", monologue).startswith(
        "Monologue Monologue 1 cannot be deleted: 2 participants were assigned a prefix of it"
    )


def test_the_length_of_a_monologue_with_participants_cannot_change(study):
    m1, m2 = study.monologues.order_by("order")
    participant(study, m1)
    assert refusal(study, "monologue_length", m1).startswith(
        "The number of utterances of Monologue 1 cannot change: 1 participant"
    )
    allowed(study, "monologue_length", m2)


def test_the_order_of_a_monologue_with_participants_or_mentions_cannot_change(study):
    m1, m2 = study.monologues.order_by("order")
    participant(study, m1)
    assert refusal(study, "utterance_order", m1).startswith(
        "The order of the utterances of Monologue 1 cannot change: 1 participant was assigned"
    )
    mention(m2.utterances.get(order=1))
    assert refusal(study, "utterance_order", m2).startswith(
        "The order of the utterances of Monologue 2 cannot change: 1 mention was made reading"
    )


def test_test_runs_do_not_freeze_the_material(study):
    monologue = study.monologues.get(slug="m1")
    participant(study, monologue, is_test=True, answered=True)
    allowed(study, "monologue_length", monologue)
    allowed(study, "object_delete", study.scene_objects.first())


@pytest.mark.parametrize(
    ("change", "verb"), [("object_delete", "deleted"), ("object_reslug", "given another slug")]
)
def test_an_object_with_mentions_cannot_be_deleted_or_reslugged(study, change, verb):
    ball = study.scene_objects.get(slug="ball")
    box = study.scene_objects.get(slug="box")
    mention(study.monologues.first().utterances.first(), ball)
    assert refusal(study, change, ball).startswith(
        f"Object Ball cannot be {verb}: 1 mention links it."
    )
    allowed(study, change, box)


def test_an_object_with_adjudicated_statuses_cannot_be_deleted(study):
    ball = study.scene_objects.get(slug="ball")
    Adjudication.objects.create(
        utterance=study.monologues.first().utterances.first(), scene_object=ball, status="N"
    )
    assert "adjudicated statuses name it" in refusal(study, "object_delete", ball)


@pytest.mark.parametrize(
    ("change", "verb"), [("object_delete", "deleted"), ("object_reslug", "given another slug")]
)
def test_no_object_can_be_deleted_or_reslugged_once_participants_answered(study, change, verb):
    participant(study, study.monologues.first(), answered=True)
    participant(study, study.monologues.first())  # assigned, not answered yet
    box = study.scene_objects.get(slug="box")
    assert refusal(study, change, box).startswith(
        f"Object Box cannot be {verb}: 1 participant answered about this scene"
    )


def test_every_refusing_guard_is_listed(study):
    utterance = study.monologues.get(slug="m1").utterances.get(order=1)
    mention(utterance)
    participant(study, utterance.monologue)
    with pytest.raises(MaterialProtected) as caught:
        material_check(study=study, change="utterance_delete", target=utterance)
    assert len(caught.value.problems) == 2
    assert all(HINT in problem for problem in caught.value.problems)


def test_a_guard_is_registered_once():
    from studies import protection

    before = list(protection._guards)
    register_guard(before[0])
    assert protection._guards == before


def test_a_harmless_edit_is_recorded_and_shown_on_the_study_page(client, study):
    researcher = ResearcherFactory()
    material_change_record(study=study, user=researcher, what="Renamed Ball to Red ball.")
    change = study.changes.get()
    assert (change.user, change.what) == (researcher, "Renamed Ball to Red ball.")
    client.force_login(researcher)
    page = client.get(f"/studies/{study.slug}/").content.decode()
    assert f"{researcher.username}: Renamed Ball to Red ball." in page
    assert study_readiness(study=study) == []
