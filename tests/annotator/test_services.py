"""Mention services: every validation rule, undo/redo, submissions, adjudication, gold import."""

import pytest
from django.core.exceptions import PermissionDenied, ValidationError
from django.db import IntegrityError, transaction

from annotator import services
from annotator.models import Adjudication, Assignment, Mention, MentionAction, Submission
from tests.factories import MonologueFactory, SceneObjectFactory, UserFactory

TEXT = "Take the tube and put it in the box."


def change(annotator, s, start, end, objects=None, **kw):
    utterance = kw.pop("utterance", s["u1"])
    return services.mention_create(
        annotator=annotator,
        utterance=utterance,
        start=start,
        end=end,
        text=kw.pop("text", utterance.text[start:end]),
        object_ids=[o.id for o in ([s["tube"]] if objects is None else objects)],
        **kw,
    )


def create(annotator, s, start, end, objects=None, **kw):
    return change(annotator, s, start, end, objects, **kw).mention


def test_create_stores_span_objects_and_logs_the_action(small_study, annotator):
    mention = create(annotator, small_study, 5, 13, is_topic=True)
    assert (mention.text, mention.is_topic) == ("the tube", True)
    assert list(mention.objects_linked.all()) == [small_study["tube"]]
    assert MentionAction.objects.get().kind == "create"
    assert Submission.objects.get().state == "in_progress"


@pytest.mark.parametrize(
    ("start", "end", "message"),
    [
        (-1, 4, "outside the text"),
        (30, 40, "outside the text"),
        (8, 8, "must start before it ends"),
        (9, 5, "must start before it ends"),
    ],
)
def test_create_rejects_spans_outside_or_empty(small_study, annotator, start, end, message):
    with pytest.raises(ValidationError, match=message):
        create(annotator, small_study, start, end, text="x")
    assert Mention.objects.count() == 0


def test_create_rejects_text_that_does_not_match(small_study, annotator):
    with pytest.raises(ValidationError, match="is 'the tube', not 'the tubes'"):
        create(annotator, small_study, 5, 13, text="the tubes")
    assert Mention.objects.count() == 0


def test_create_rejects_no_object_duplicate_or_foreign_objects(small_study, annotator):
    with pytest.raises(ValidationError, match="at least one object"):
        create(annotator, small_study, 5, 13, objects=[])
    with pytest.raises(ValidationError, match="linked twice"):
        create(annotator, small_study, 5, 13, objects=[small_study["tube"], small_study["tube"]])
    foreign = SceneObjectFactory()
    with pytest.raises(ValidationError, match="Unknown object"):
        create(annotator, small_study, 5, 13, objects=[foreign])
    assert Mention.objects.count() == 0


def test_partial_overlap_is_rejected_but_nesting_and_identical_spans_are_allowed(
    small_study, annotator
):
    create(annotator, small_study, 5, 13)  # "the tube"
    with pytest.raises(ValidationError, match="overlaps 'the tube' partly"):
        create(annotator, small_study, 9, 17)  # "tube and"
    create(annotator, small_study, 9, 13)  # "tube", nested
    create(annotator, small_study, 0, 13)  # "Take the tube", enclosing
    create(annotator, small_study, 5, 13, objects=[small_study["box"]])  # same span, other object
    with pytest.raises(ValidationError, match="already linked to that object"):
        create(annotator, small_study, 5, 13)
    with pytest.raises(ValidationError, match="already linked to that object"):
        create(annotator, small_study, 5, 13, objects=[small_study["box"]])
    assert Mention.objects.count() == 4


def test_overlap_rule_is_per_annotator(small_study, annotator, other_annotator):
    create(annotator, small_study, 5, 13)
    create(other_annotator, small_study, 9, 17)
    assert Mention.objects.count() == 2


def test_database_refuses_start_not_before_end(small_study, annotator):
    with pytest.raises(IntegrityError), transaction.atomic():
        Mention.objects.create(annotator=annotator, utterance=small_study["u1"], start=5, end=5)


def test_switching_to_explicit_assignment_keeps_every_annotator_assigned(
    small_study, annotator, other_annotator
):
    study = small_study["study"]
    m2 = MonologueFactory(study=study, slug="m2", order=2)
    services.annotation_settings_update(study=study, max_topics=2, assignment_mode="explicit")
    everyone = {
        (user.id, monologue.id)
        for user in (annotator, other_annotator)
        for monologue in (small_study["monologue"], m2)
    }
    assert set(Assignment.objects.values_list("annotator", "monologue")) == everyone
    create(annotator, small_study, 5, 13)
    # Saving the settings again in explicit mode, or switching back and forth, adds nothing.
    services.annotation_settings_update(study=study, max_topics=3, assignment_mode="explicit")
    assert Assignment.objects.count() == 4
    # Assignments stored before apply again as they were.
    services.assignments_replace(study=study, pairs=[(annotator.id, m2.id)])
    services.annotation_settings_update(study=study, max_topics=2, assignment_mode="everyone")
    services.annotation_settings_update(study=study, max_topics=2, assignment_mode="explicit")
    assert list(Assignment.objects.values_list("annotator", "monologue")) == [(annotator.id, m2.id)]


def test_unassigned_monologue_is_refused(small_study, annotator):
    services.annotation_settings_update(
        study=small_study["study"], max_topics=2, assignment_mode="explicit"
    )
    services.assignments_replace(study=small_study["study"], pairs=[])
    with pytest.raises(PermissionDenied):
        create(annotator, small_study, 5, 13)
    Assignment.objects.create(annotator=annotator, monologue=small_study["monologue"])
    create(annotator, small_study, 5, 13)


def test_user_without_annotator_role_is_refused(small_study):
    with pytest.raises(PermissionDenied):
        create(UserFactory(), small_study, 5, 13)


def test_update_relinks_and_toggles_topic_and_refuses_others(
    small_study, annotator, other_annotator
):
    mention = create(annotator, small_study, 5, 13)
    services.mention_update(
        annotator=annotator, mention=mention, object_ids=[small_study["box"].id], is_topic=True
    )
    mention.refresh_from_db()
    assert [o.slug for o in mention.objects_linked.all()] == ["box"]
    assert mention.is_topic
    with pytest.raises(PermissionDenied):
        services.mention_update(annotator=other_annotator, mention=mention, is_topic=False)
    with pytest.raises(PermissionDenied):
        services.mention_delete(annotator=other_annotator, mention=mention)


def test_undo_and_redo_walk_back_and_forth_through_every_kind_of_action(small_study, annotator):
    monologue = small_study["monologue"]
    mention = create(annotator, small_study, 5, 13)
    services.mention_update(annotator=annotator, mention=mention, is_topic=True)
    services.mention_delete(annotator=annotator, mention=Mention.objects.get())

    services.action_undo(annotator=annotator, monologue=monologue)  # undelete
    restored = Mention.objects.get()
    assert (restored.id, restored.is_topic) == (mention.id, True)
    services.action_undo(annotator=annotator, monologue=monologue)  # topic off
    assert not Mention.objects.get().is_topic
    services.action_undo(annotator=annotator, monologue=monologue)  # uncreate
    assert Mention.objects.count() == 0
    with pytest.raises(ValidationError, match="Nothing to undo"):
        services.action_undo(annotator=annotator, monologue=monologue)

    services.action_redo(annotator=annotator, monologue=monologue)
    assert Mention.objects.get().objects_linked.get() == small_study["tube"]
    services.action_redo(annotator=annotator, monologue=monologue)
    assert Mention.objects.get().is_topic
    services.action_redo(annotator=annotator, monologue=monologue)
    assert Mention.objects.count() == 0
    with pytest.raises(ValidationError, match="Nothing to redo"):
        services.action_redo(annotator=annotator, monologue=monologue)


def test_a_new_action_drops_the_redo_history(small_study, annotator):
    monologue = small_study["monologue"]
    create(annotator, small_study, 5, 13)
    create(annotator, small_study, 14, 17)  # "and"
    services.action_undo(annotator=annotator, monologue=monologue)
    result = change(annotator, small_study, 31, 34)
    assert result.history == {"can_undo": 2, "can_redo": 0}
    assert list(MentionAction.objects.values_list("seq", "undone")) == [(1, False), (2, False)]
    with pytest.raises(ValidationError, match="Nothing to redo"):
        services.action_redo(annotator=annotator, monologue=monologue)


def test_undo_history_is_per_annotator(small_study, annotator, other_annotator):
    create(annotator, small_study, 5, 13)
    with pytest.raises(ValidationError, match="Nothing to undo"):
        services.action_undo(annotator=other_annotator, monologue=small_study["monologue"])
    assert Mention.objects.count() == 1


def test_submitted_monologue_is_read_only_until_reopened(small_study, annotator, researcher):
    monologue = small_study["monologue"]
    mention = create(annotator, small_study, 5, 13)
    services.submission_submit(annotator=annotator, monologue=monologue)
    for call in (
        lambda: create(annotator, small_study, 31, 34),
        lambda: services.mention_update(annotator=annotator, mention=mention, is_topic=True),
        lambda: services.mention_delete(annotator=annotator, mention=mention),
        lambda: services.action_undo(annotator=annotator, monologue=monologue),
        lambda: services.submission_submit(annotator=annotator, monologue=monologue),
    ):
        with pytest.raises(ValidationError, match="read-only"):
            call()
    services.submission_reopen(annotator=annotator, monologue=monologue, by=researcher)
    submission = Submission.objects.get()
    assert (submission.state, submission.reopened_by) == ("in_progress", researcher)
    create(annotator, small_study, 31, 34)
    with pytest.raises(ValidationError, match="Only a submitted monologue"):
        services.submission_reopen(annotator=annotator, monologue=monologue, by=researcher)


def test_settings_validation(small_study):
    with pytest.raises(ValidationError, match="at least one topic"):
        services.annotation_settings_update(
            study=small_study["study"], max_topics=0, assignment_mode="everyone"
        )
    with pytest.raises(ValidationError, match="Unknown assignment mode"):
        services.annotation_settings_update(
            study=small_study["study"], max_topics=2, assignment_mode="random"
        )


def test_assignments_replace_checks_monologues_and_annotators(small_study, annotator):
    study, monologue = small_study["study"], small_study["monologue"]
    services.assignments_replace(study=study, pairs=[(annotator.id, monologue.id)])
    assert Assignment.objects.count() == 1
    with pytest.raises(ValidationError, match="not an annotator"):
        services.assignments_replace(study=study, pairs=[(UserFactory().id, monologue.id)])
    with pytest.raises(ValidationError, match="not part of this study"):
        services.assignments_replace(study=study, pairs=[(annotator.id, 99999)])
    assert Assignment.objects.count() == 1
    services.assignments_replace(study=study, pairs=[])
    assert Assignment.objects.count() == 0


def test_adjudication_keeps_history_and_one_current_decision(small_study, researcher):
    u1, tube = small_study["u1"], small_study["tube"]
    services.adjudication_set(utterance=u1, scene_object=tube, status="M", user=researcher)
    services.adjudication_set(utterance=u1, scene_object=tube, status="T", user=researcher)
    assert Adjudication.objects.count() == 2
    current = Adjudication.objects.get(is_current=True)
    assert (current.status, current.decided_by) == ("T", researcher)
    with pytest.raises(ValidationError, match="Unknown status 'X'"):
        services.adjudication_set(utterance=u1, scene_object=tube, status="X", user=researcher)
    with pytest.raises(ValidationError, match="different studies"):
        services.adjudication_set(
            utterance=u1, scene_object=SceneObjectFactory(), status="M", user=researcher
        )


def test_gold_import_is_atomic_and_names_every_bad_row(small_study):
    study = small_study["study"]
    rows = [
        {"monologue": "m1", "utterance": 1, "object": "tube", "status": "T"},
        ("m1", "x", "tube", "T"),
        ("m1", 9, "tube", "T"),
        ("m1", 1, "lamp", "T"),
        ("m1", 1, "box", "Q"),
        ("m1", 1),
    ]
    with pytest.raises(ValidationError) as error:
        services.gold_import(study=study, rows=rows)
    assert error.value.messages == [
        "row 2: utterance 'x' is not a number",
        "row 3: no utterance 9 in monologue 'm1'",
        "row 4: unknown object 'lamp'",
        "row 5: status 'Q' is not N, M or T",
        "row 6: expected 4 values, got 2",
    ]
    assert Adjudication.objects.count() == 0
    assert services.gold_import(study=study, rows=[rows[0], ("m1", "2", "box", "N")]) == 2
    assert sorted(Adjudication.objects.values_list("status", flat=True)) == ["N", "T"]
    services.gold_import(study=study, rows=[rows[0], ("m1", "2", "box", "M")])
    assert Adjudication.objects.count() == 3  # the unchanged row added no decision
    assert sorted(
        Adjudication.objects.filter(is_current=True).values_list("status", flat=True)
    ) == ["M", "T"]


def test_gold_import_refuses_one_item_given_two_statuses(small_study):
    with pytest.raises(ValidationError, match="given twice, differently"):
        services.gold_import(
            study=small_study["study"], rows=[("m1", 1, "tube", "T"), ("m1", 1, "tube", "M")]
        )
    assert Adjudication.objects.count() == 0
