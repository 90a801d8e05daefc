"""The cue layer's services and selectors: every validation rule, undo, step 22's input."""

import pytest
from django.core.exceptions import PermissionDenied, ValidationError

from annotator import cue_selectors, cues, services
from annotator.models import (
    AnnotationSettings,
    Cue,
    CueKind,
    CueSource,
    MentionAction,
    Submission,
)
from studies.models import ProbePoint
from tests.factories import AnnotatorFactory, SceneObjectFactory, StudyFactory

pytestmark = pytest.mark.django_db


def mark(annotator, data, *, kind="gesture", obj="tube", start=0.5, end=1.0):
    return cues.cue_create(
        annotator=annotator,
        monologue=data["monologue"],
        kind_id=data["kinds"][kind].id,
        object_id=data[obj].id,
        start=start,
        end=end,
    )


def test_a_cue_is_stored_with_its_source_and_logged(cue_study):
    annotator = AnnotatorFactory()
    cue = mark(annotator, cue_study)
    assert cue.source.annotator == annotator
    assert (cue.start_seconds, cue.end_seconds, cue.kind.name) == (0.5, 1.0, "gesture")
    action = MentionAction.objects.get(annotator=annotator)
    assert (action.layer, action.kind) == ("cue", "create")
    assert cue.history == {"can_undo": 1, "can_redo": 0}


def test_every_study_gets_gaze_and_gesture_once(small_study):
    study = small_study["study"]
    cues.cue_kinds_ensure(study=study)
    kinds = cues.cue_kinds_ensure(study=study)
    assert [(k.name, k.counts_as) for k in kinds] == [("gaze", "gaze"), ("gesture", "gesture")]


@pytest.mark.parametrize(
    ("start", "end", "message"),
    [
        (-0.1, 1.0, cues.STARTS_BEFORE_ZERO),
        (1.0, 1.0, cues.ENDS_BEFORE_START),
        (1.2, 1.0, cues.ENDS_BEFORE_START),
        (1.0, 4.5, "The cue ends at 4.500 s, after the recording's end (3.900 s)."),
        (float("nan"), 1.0, cues.NOT_A_NUMBER),
    ],
)
def test_times_outside_the_recording_are_refused(cue_study, start, end, message):
    with pytest.raises(ValidationError) as error:
        mark(AnnotatorFactory(), cue_study, start=start, end=end)
    assert error.value.messages == [message]
    assert not Cue.objects.exists() and not MentionAction.objects.exists()


def test_a_kind_or_object_of_another_study_is_refused(cue_study):
    other = StudyFactory(slug="other")
    foreign_kind = cues.cue_kinds_ensure(study=other)[0]
    foreign_object = SceneObjectFactory(study=other, slug="cup", order=1)
    annotator = AnnotatorFactory()
    base = {"annotator": annotator, "monologue": cue_study["monologue"], "start": 0, "end": 1}
    with pytest.raises(ValidationError) as error:
        cues.cue_create(**base, kind_id=foreign_kind.id, object_id=cue_study["tube"].id)
    assert error.value.messages == [cues.UNKNOWN_KIND]
    with pytest.raises(ValidationError) as error:
        cues.cue_create(**base, kind_id=cue_study["kinds"]["gaze"].id, object_id=foreign_object.id)
    assert error.value.messages == [cues.UNKNOWN_OBJECT]
    assert not Cue.objects.exists()


def test_without_a_recording_there_is_nothing_to_mark(cue_study):
    cue_study["monologue"].recording.delete()
    cue_study["monologue"].refresh_from_db()
    with pytest.raises(ValidationError) as error:
        mark(AnnotatorFactory(), cue_study)
    assert error.value.messages == [cues.NO_RECORDING]


def test_a_study_of_mentions_only_takes_no_cues(cue_study):
    AnnotationSettings.objects.filter(study=cue_study["study"]).update(layers="mentions")
    cue_study["monologue"].study.refresh_from_db()
    with pytest.raises(PermissionDenied, match=cues.NO_CUE_LAYER):
        mark(AnnotatorFactory(), cue_study)


def test_only_chosen_annotators_mark_cues_when_chosen(cue_study):
    chosen, other = AnnotatorFactory(), AnnotatorFactory()
    cues.cue_layers_update(
        study=cue_study["study"],
        layers="both",
        cue_annotators_mode="chosen",
        cue_annotator_ids=[chosen.id],
    )
    cue_study["monologue"].study.refresh_from_db()
    mark(chosen, cue_study)
    with pytest.raises(PermissionDenied, match=cues.NOT_A_CUE_ANNOTATOR):
        mark(other, cue_study)
    assert Cue.objects.count() == 1


def test_a_submitted_monologue_is_read_only_until_reopened(cue_study):
    annotator = AnnotatorFactory()
    cue = mark(annotator, cue_study)
    services.submission_submit(annotator=annotator, monologue=cue_study["monologue"])
    with pytest.raises(ValidationError) as error:
        mark(annotator, cue_study, start=2.0, end=2.5)
    assert error.value.messages == [services.READ_ONLY_MESSAGE]
    with pytest.raises(ValidationError):
        cues.cue_update(annotator=annotator, cue=cue, start=0.1)
    with pytest.raises(ValidationError):
        cues.cue_delete(annotator=annotator, cue=cue)
    services.submission_reopen(annotator=annotator, monologue=cue_study["monologue"], by=None)
    cues.cue_update(annotator=annotator, cue=cue, start=0.1)
    assert Cue.objects.get().start_seconds == 0.1


def test_another_annotators_cue_cannot_be_changed(cue_study):
    cue = mark(AnnotatorFactory(), cue_study)
    intruder = AnnotatorFactory()
    with pytest.raises(PermissionDenied, match=cues.NOT_YOUR_CUE):
        cues.cue_update(annotator=intruder, cue=cue, start=0.1)
    with pytest.raises(PermissionDenied, match=cues.NOT_YOUR_CUE):
        cues.cue_delete(annotator=intruder, cue=cue)
    assert Cue.objects.get().start_seconds == 0.5


def test_an_update_is_checked_like_a_create(cue_study):
    annotator = AnnotatorFactory()
    cue = mark(annotator, cue_study)
    with pytest.raises(ValidationError) as error:
        cues.cue_update(annotator=annotator, cue=cue, end=0.4)
    assert error.value.messages == [cues.ENDS_BEFORE_START]
    cue.refresh_from_db()
    assert cue.end_seconds == 1.0


def test_undo_and_redo_take_back_cues_and_mentions_in_one_history(cue_study):
    annotator = AnnotatorFactory()
    monologue = cue_study["monologue"]
    cue = mark(annotator, cue_study)
    cues.cue_update(annotator=annotator, cue=cue, kind_id=cue_study["kinds"]["gaze"].id, end=2.0)
    services.mention_create(
        annotator=annotator,
        utterance=cue_study["u1"],
        start=5,
        end=13,
        text="the tube",
        object_ids=[cue_study["tube"].id],
    )
    services.action_undo(annotator=annotator, monologue=monologue)
    assert not annotator.mentions.exists()
    services.action_undo(annotator=annotator, monologue=monologue)
    cue.refresh_from_db()
    assert (cue.kind.name, cue.end_seconds) == ("gesture", 1.0)
    services.action_undo(annotator=annotator, monologue=monologue)
    assert not Cue.objects.exists()
    services.action_redo(annotator=annotator, monologue=monologue)
    assert Cue.objects.get().id == cue.id
    cues.cue_delete(annotator=annotator, cue=Cue.objects.get())
    services.action_undo(annotator=annotator, monologue=monologue)
    assert Cue.objects.get().end_seconds == 1.0


def test_cue_kinds_are_added_checked_and_removed(cue_study):
    study = cue_study["study"]
    held = cues.cue_kind_add(study=study, name="  Holds   up ", counts_as="gesture")
    assert (held.name, held.counts_as, held.position) == ("holds up", "gesture", 2)
    for name, counts_as, message in [
        ("", "gaze", "Name the kind of cue."),
        ("x" * 41, "gaze", "A cue kind's name may be at most 40 characters."),
        ("nod", "smile", "A cue kind counts as gaze or as gesture."),
        ("holds up", "gesture", "The study already has the cue kind 'holds up'."),
    ]:
        with pytest.raises(ValidationError) as error:
            cues.cue_kind_add(study=study, name=name, counts_as=counts_as)
        assert error.value.messages == [message]
    with pytest.raises(ValidationError, match="Every study has the cue kind 'gaze'"):
        cues.cue_kind_remove(study=study, kind=cue_study["kinds"]["gaze"])
    cue_study["kinds"]["holds up"] = held
    cue = mark(AnnotatorFactory(), cue_study, kind="holds up")
    with pytest.raises(ValidationError, match="Cues of the kind 'holds up' exist"):
        cues.cue_kind_remove(study=study, kind=held)
    cue.delete()
    cues.cue_kind_remove(study=study, kind=held)
    assert not CueKind.objects.filter(name="holds up").exists()


def test_layers_setting_is_checked(cue_study):
    study = cue_study["study"]
    for layers, mode, ids, message in [
        ("video", "assigned", [], "Unknown annotation layers 'video'."),
        ("cues", "some", [], "Unknown choice of cue annotators 'some'."),
        (
            "cues",
            "chosen",
            [],
            "Choose at least one cue annotator, or let every annotator mark cues.",
        ),
    ]:
        with pytest.raises(ValidationError) as error:
            cues.cue_layers_update(
                study=study, layers=layers, cue_annotators_mode=mode, cue_annotator_ids=ids
            )
        assert error.value.messages == [message]
    researcher = StudyFactory(slug="x").pk  # any id that is no annotator's
    with pytest.raises(ValidationError, match="Not annotators"):
        cues.cue_layers_update(
            study=study,
            layers="cues",
            cue_annotators_mode="chosen",
            cue_annotator_ids=[researcher + 10_000],
        )
    assert AnnotationSettings.objects.get(study=study).layers == "both"


def test_step_bounds_follow_the_words(cue_study):
    monologue = cue_study["monologue"]
    assert cue_selectors.step_bounds(monologue=monologue) == [(0.0, 2.55), (2.55, 3.6)]
    # A probe point after "tube" (offset 13) ends step 1 with that word, at 0.3 + 3 x 0.25.
    ProbePoint.objects.create(utterance=cue_study["u1"], offset=13)
    assert cue_selectors.step_bounds(monologue=monologue) == [
        (0.0, 1.05),
        (1.05, 2.55),
        (2.55, 3.6),
    ]


def test_only_submitted_annotators_and_imports_count_in_step_22(cue_study):
    monologue = cue_study["monologue"]
    done, busy, silent = AnnotatorFactory(), AnnotatorFactory(), AnnotatorFactory()
    mark(done, cue_study, start=0.5, end=1.0)
    mark(busy, cue_study, start=2.7, end=3.0, kind="gaze", obj="box")
    for annotator in (done, silent):
        services.submission_submit(annotator=annotator, monologue=monologue)
    imported = CueSource.objects.create(monologue=monologue, imported_name="take1.eaf")
    Cue.objects.create(
        source=imported,
        kind=cue_study["kinds"]["gaze"],
        scene_object=cue_study["box"],
        start_seconds=3.0,
        end_seconds=3.2,
    )
    intervals, keys = cue_selectors.cue_intervals(monologue=monologue)
    assert keys == [done.username, silent.username, f"take1.eaf#{imported.pk}"]
    assert [(i.annotator, i.object, i.kind) for i in intervals] == [
        (done.username, "tube", "gesture"),
        (f"take1.eaf#{imported.pk}", "box", "gaze"),
    ]
    table = {(row[1], row[2]): row[3:] for row in cue_selectors.cue_table(study=cue_study["study"])}
    # Three cue annotators: one gestured at the tube in step 1, the import gazed at the box in 2.
    assert table[(1, "tube")] == (2 / 3, 0.0, 1 / 3)
    assert table[(2, "box")] == (2 / 3, 1 / 3, 0.0)
    assert table[(2, "tube")] == (1.0, 0.0, 0.0)
    assert len(table) == 4


def test_a_monologue_without_timing_has_no_word_timing(cue_study, small_study):
    assert cue_selectors.monologue_has_word_timing(monologue=cue_study["monologue"])
    cue_study["u2"].words.update(start_seconds=None, end_seconds=None)
    assert not cue_selectors.monologue_has_word_timing(monologue=cue_study["monologue"])


def test_an_object_or_monologue_with_cues_is_protected(cue_study):
    from studies.monologues import monologue_delete
    from studies.objects import object_delete
    from studies.protection import MaterialProtected

    mark(AnnotatorFactory(), cue_study)
    with pytest.raises(MaterialProtected, match="cannot be deleted: 1 cue points at it"):
        object_delete(scene_object=cue_study["tube"], user=None)
    # Marking made the annotator's submission row, which protects the monologue too.
    Submission.objects.all().delete()
    with pytest.raises(MaterialProtected, match=r"cannot be deleted: it has 1 cue\."):
        monologue_delete(monologue=cue_study["monologue"])
    assert Cue.objects.count() == 1
