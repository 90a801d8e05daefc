"""Write operations of annotation: mentions, undo/redo, submissions, assignments, gold."""

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from django.contrib.auth.models import AbstractBaseUser
from django.core.exceptions import PermissionDenied, ValidationError
from django.db import transaction
from django.db.models import Count, Max
from django.utils import timezone

from annotator import cue_selectors, selectors
from annotator.models import (
    Adjudication,
    AnnotationSettings,
    Assignment,
    Cue,
    CueKind,
    CueSource,
    Mention,
    MentionAction,
    Submission,
    SuggestionRejection,
)
from modeling.engine.statuses import LINGUISTIC_STATUSES
from studies.models import Monologue, SceneObject, Study, Utterance

READ_ONLY_MESSAGE = "This monologue is submitted and read-only until a researcher reopens it."
NOTE_MAX_LENGTH = Mention._meta.get_field("note").max_length
NOTE_TOO_LONG = f"A note may be at most {NOTE_MAX_LENGTH} characters."
SUGGESTIONS_OFF_MESSAGE = "Suggestions are turned off for this study."
NO_MENTION_LAYER = "Mentions are not annotated in this study: it annotates cues only."


def mention_snapshot(mention: Mention, object_ids: Sequence[int] | None = None) -> dict[str, Any]:
    """Return the JSON-safe state of a mention that undo and redo restore."""
    if object_ids is None:
        object_ids = [obj.id for obj in mention.objects_linked.all()]
    return {
        "id": mention.id,
        "utterance": mention.utterance_id,
        "start": mention.start,
        "end": mention.end,
        "text": mention.text,
        "is_topic": mention.is_topic,
        "note": mention.note,
        "is_unsure": mention.is_unsure,
        "suggested": mention.suggested,
        "objects": sorted(object_ids),
    }


def _link(mention: Mention, object_ids: Sequence[int], *, new: bool = False) -> None:
    """Replace the mention's objects (one query each way) and remember them for the answer."""
    through = Mention.objects_linked.through
    if not new:
        through.objects.filter(mention_id=mention.id).delete()
    through.objects.bulk_create(
        through(mention_id=mention.id, sceneobject_id=object_id) for object_id in object_ids
    )
    mention.object_ids = sorted(object_ids)


def _open_submission(*, annotator: AbstractBaseUser, monologue: Monologue) -> Submission:
    """Lock the annotator's submission row of monologue, refusing a submitted one."""
    if not selectors.monologue_is_assigned(annotator=annotator, monologue=monologue):
        raise PermissionDenied("This monologue is not assigned to you.")
    # The row lock serialises one annotator's concurrent writes to one monologue, so the
    # overlap check and the action sequence cannot race.
    submission, _ = Submission.objects.select_for_update().get_or_create(
        annotator=annotator, monologue=monologue
    )
    if submission.state == Submission.State.SUBMITTED:
        raise ValidationError(READ_ONLY_MESSAGE)
    return submission


def _checked_objects(*, study_id: int, object_ids: Sequence[int]) -> list[int]:
    """Return object_ids after checking that each names a distinct object of the study."""
    if not object_ids:
        raise ValidationError("Link the mention to at least one object.")
    if len(set(object_ids)) != len(object_ids):
        raise ValidationError("An object is linked twice.")
    found = set(
        SceneObject.objects.filter(study_id=study_id, id__in=object_ids)
        .order_by()
        .values_list("id", flat=True)
    )
    if len(found) != len(object_ids):
        unknown = sorted(set(object_ids) - found)
        raise ValidationError(f"Unknown object(s) for this study: {unknown}.")
    return list(object_ids)


def _check_span(
    *,
    annotator: AbstractBaseUser,
    utterance: Utterance,
    start: int,
    end: int,
    text: str,
    object_ids: Sequence[int],
    exclude_id: int | None = None,
) -> None:
    """Raise ValidationError unless the span is inside the text, matches it and nests cleanly."""
    length = len(utterance.text)
    if start < 0 or end > length:
        raise ValidationError(f"The span {start}..{end} is outside the text (0..{length}).")
    if start >= end:
        raise ValidationError("A mention must start before it ends.")
    actual = utterance.text[start:end]
    if actual != text:
        raise ValidationError(
            f"The text at {start}..{end} is {actual!r}, not {text!r}; reload the page."
        )
    others = Mention.objects.filter(annotator=annotator, utterance=utterance)
    if exclude_id is not None:
        others = others.exclude(id=exclude_id)
    others = others.order_by("start", "end", "id").values_list("id", "start", "end", "text")
    same_span: dict[int, str] = {}
    for other_id, other_start, other_end, other_text in others:
        overlaps = start < other_end and other_start < end
        nested = (other_start <= start and end <= other_end) or (
            start <= other_start and other_end <= end
        )
        if overlaps and not nested:
            raise ValidationError(
                f"The span overlaps {other_text!r} partly; spans may nest but not cross."
            )
        if other_start == start and other_end == end:
            same_span[other_id] = other_text
    # Identical spans are rare, so their objects are only looked up when there are some.
    if same_span:
        linked = (
            Mention.objects_linked.through.objects.filter(
                mention_id__in=same_span, sceneobject_id__in=object_ids
            )
            .order_by("mention_id")
            .values_list("mention_id", flat=True)
            .first()
        )
        if linked is not None:
            raise ValidationError(
                f"{same_span[linked]!r} is already linked to that object; relink it instead."
            )


def _log(
    *,
    annotator: AbstractBaseUser,
    monologue: Monologue,
    kind: str,
    before: dict | None,
    after: dict | None,
    layer: str = MentionAction.Layer.MENTION,
) -> MentionAction:
    """Append an action to the annotator's history of monologue, dropping what was undone."""
    history = MentionAction.objects.filter(annotator=annotator, monologue=monologue)
    # How many actions are done and undone, and the latest seq of each, in one grouped query.
    groups = history.order_by().values_list("undone").annotate(n=Count("id"), last=Max("seq"))
    totals = {undone: (n, last) for undone, n, last in groups}
    n_done, last_done = totals.get(False, (0, 0))
    if True in totals:
        history.filter(undone=True).delete()
    action = MentionAction.objects.create(
        annotator=annotator,
        monologue=monologue,
        seq=last_done + 1,
        kind=kind,
        layer=layer,
        before=before,
        after=after,
    )
    # What the page's Undo and Redo buttons need, known here without another query.
    action.history = {"can_undo": n_done + 1, "can_redo": 0}
    return action


@transaction.atomic
def mention_create(
    *,
    annotator: AbstractBaseUser,
    utterance: Utterance,
    start: int,
    end: int,
    text: str,
    object_ids: Sequence[int],
    is_topic: bool = False,
    suggested: bool = False,
) -> Mention:
    """Store a new mention after checking span, objects, assignment and submission state."""
    monologue = utterance.monologue
    _open_submission(annotator=annotator, monologue=monologue)
    if not cue_selectors.study_has_mention_layer(study=monologue.study):
        raise ValidationError(NO_MENTION_LAYER)
    if suggested and not selectors.annotation_settings_for(study=monologue.study).suggestions:
        raise ValidationError(SUGGESTIONS_OFF_MESSAGE)
    object_ids = _checked_objects(study_id=monologue.study_id, object_ids=object_ids)
    _check_span(
        annotator=annotator,
        utterance=utterance,
        start=start,
        end=end,
        text=text,
        object_ids=object_ids,
    )
    mention = Mention.objects.create(
        annotator=annotator,
        utterance=utterance,
        start=start,
        end=end,
        text=text,
        is_topic=is_topic,
        suggested=suggested,
    )
    _link(mention, object_ids, new=True)
    mention.history = _log(
        annotator=annotator,
        monologue=monologue,
        kind=MentionAction.Kind.CREATE,
        before=None,
        after=mention_snapshot(mention, object_ids),
    ).history
    return mention


@transaction.atomic
def suggestion_reject(
    *, annotator: AbstractBaseUser, utterance: Utterance, start: int, end: int, text: str
) -> SuggestionRejection:
    """Hide a suggested span from annotator for good (rejecting it twice keeps one record)."""
    monologue = utterance.monologue
    _open_submission(annotator=annotator, monologue=monologue)
    if not selectors.annotation_settings_for(study=monologue.study).suggestions:
        raise ValidationError(SUGGESTIONS_OFF_MESSAGE)
    length = len(utterance.text)
    if not 0 <= start < end <= length:
        raise ValidationError(f"The span {start}..{end} is not inside the text (0..{length}).")
    actual = utterance.text[start:end]
    if actual != text:
        raise ValidationError(
            f"The text at {start}..{end} is {actual!r}, not {text!r}; reload the page."
        )
    rejection, _ = SuggestionRejection.objects.get_or_create(
        annotator=annotator, utterance=utterance, start=start, end=end, defaults={"text": text}
    )
    return rejection


@transaction.atomic
def mention_update(
    *,
    annotator: AbstractBaseUser,
    mention: Mention,
    object_ids: Sequence[int] | None = None,
    is_topic: bool | None = None,
    note: str | None = None,
    is_unsure: bool | None = None,
) -> Mention:
    """Relink a mention, set its topic or unsure flag, and/or replace its note."""
    if mention.annotator_id != annotator.pk:
        raise PermissionDenied("This is not your mention.")
    monologue = mention.utterance.monologue
    _open_submission(annotator=annotator, monologue=monologue)
    if note is not None and len(note) > NOTE_MAX_LENGTH:
        raise ValidationError(NOTE_TOO_LONG)
    before = mention_snapshot(mention)
    if object_ids is not None:
        object_ids = _checked_objects(study_id=monologue.study_id, object_ids=object_ids)
        _check_span(
            annotator=annotator,
            utterance=mention.utterance,
            start=mention.start,
            end=mention.end,
            text=mention.text,
            object_ids=object_ids,
            exclude_id=mention.id,
        )
        _link(mention, object_ids)
    if is_topic is not None:
        mention.is_topic = is_topic
    if note is not None:
        mention.note = note
    if is_unsure is not None:
        mention.is_unsure = is_unsure
    mention.save()
    after = mention_snapshot(mention, object_ids if object_ids is not None else before["objects"])
    mention.object_ids = after["objects"]
    if after != before:
        _log(
            annotator=annotator,
            monologue=monologue,
            kind=MentionAction.Kind.UPDATE,
            before=before,
            after=after,
        )
    return mention


@transaction.atomic
def mention_delete(*, annotator: AbstractBaseUser, mention: Mention) -> None:
    """Delete one of the annotator's mentions."""
    if mention.annotator_id != annotator.pk:
        raise PermissionDenied("This is not your mention.")
    monologue = mention.utterance.monologue
    _open_submission(annotator=annotator, monologue=monologue)
    before = mention_snapshot(mention)
    mention.delete()
    _log(
        annotator=annotator,
        monologue=monologue,
        kind=MentionAction.Kind.DELETE,
        before=before,
        after=None,
    )


def _restore(*, annotator: AbstractBaseUser, state: dict) -> None:
    """Make the mention look exactly like the snapshot state, creating it if needed."""
    mention, _ = Mention.objects.update_or_create(
        id=state["id"],
        defaults={
            "annotator": annotator,
            "utterance_id": state["utterance"],
            "start": state["start"],
            "end": state["end"],
            "text": state["text"],
            "is_topic": state["is_topic"],
            "note": state.get("note", ""),
            "is_unsure": state.get("is_unsure", False),
            # Snapshots older than suggestions lack the flag.
            "suggested": state.get("suggested", False),
        },
    )
    mention.objects_linked.set(state["objects"])


def _remove(*, annotator: AbstractBaseUser, state: dict) -> None:
    Mention.objects.filter(id=state["id"], annotator=annotator).delete()


def _restore_cue(*, annotator: AbstractBaseUser, state: dict) -> None:
    """Make the cue look exactly like the snapshot state, creating it if needed."""
    source = CueSource.objects.filter(id=state["source"], annotator=annotator).first()
    kind = CueKind.objects.filter(id=state["kind"]).first()
    found = SceneObject.objects.filter(id=state["object"]).exists()
    if source is None or kind is None or not found:
        # A researcher may remove a kind or an object after the cue was deleted.
        raise ValidationError("The cue's kind or object no longer exists; it cannot come back.")
    Cue.objects.update_or_create(
        id=state["id"],
        defaults={
            "source": source,
            "kind": kind,
            "scene_object_id": state["object"],
            "start_seconds": state["start"],
            "end_seconds": state["end"],
        },
    )


def _remove_cue(*, annotator: AbstractBaseUser, state: dict) -> None:
    Cue.objects.filter(id=state["id"], source__annotator=annotator).delete()


def _history_step(
    *, annotator: AbstractBaseUser, monologue: Monologue, undo: bool
) -> MentionAction:
    """Revert the latest done action (undo) or re-apply the earliest undone one (redo)."""
    _open_submission(annotator=annotator, monologue=monologue)
    action = (
        MentionAction.objects.filter(annotator=annotator, monologue=monologue, undone=not undo)
        .order_by("-seq" if undo else "seq")
        .first()
    )
    if action is None:
        raise ValidationError("Nothing to undo." if undo else "Nothing to redo.")
    cue = action.layer == MentionAction.Layer.CUE
    # Undoing a create and redoing a delete both remove the mention; the rest restore a state.
    if action.kind == (MentionAction.Kind.CREATE if undo else MentionAction.Kind.DELETE):
        remove = _remove_cue if cue else _remove
        remove(annotator=annotator, state=action.after if undo else action.before)
    else:
        restore = _restore_cue if cue else _restore
        restore(annotator=annotator, state=action.before if undo else action.after)
    action.undone = undo
    action.save(update_fields=["undone"])
    return action


@transaction.atomic
def action_undo(*, annotator: AbstractBaseUser, monologue: Monologue) -> MentionAction:
    """Revert the annotator's latest action on monologue that is not undone yet."""
    return _history_step(annotator=annotator, monologue=monologue, undo=True)


@transaction.atomic
def action_redo(*, annotator: AbstractBaseUser, monologue: Monologue) -> MentionAction:
    """Apply again the annotator's earliest undone action on monologue."""
    return _history_step(annotator=annotator, monologue=monologue, undo=False)


@transaction.atomic
def submission_submit(*, annotator: AbstractBaseUser, monologue: Monologue) -> Submission:
    """Mark the annotator's work on monologue as submitted (read-only from then on)."""
    submission = _open_submission(annotator=annotator, monologue=monologue)
    if cue_selectors.monologue_cues_allowed(annotator=annotator, monologue=monologue):
        # A cue annotator who marked nothing still counts in step 22, as "none" everywhere.
        CueSource.objects.get_or_create(monologue=monologue, annotator=annotator)
    submission.state = Submission.State.SUBMITTED
    submission.submitted_at = timezone.now()
    submission.save(update_fields=["state", "submitted_at"])
    return submission


@transaction.atomic
def submission_reopen(
    *, annotator: AbstractBaseUser, monologue: Monologue, by: AbstractBaseUser | None
) -> Submission:
    """Let the annotator edit a submitted monologue again."""
    submission = (
        Submission.objects.select_for_update()
        .filter(annotator=annotator, monologue=monologue)
        .first()
    )
    if submission is None or submission.state != Submission.State.SUBMITTED:
        raise ValidationError("Only a submitted monologue can be reopened.")
    submission.state = Submission.State.IN_PROGRESS
    submission.reopened_at = timezone.now()
    submission.reopened_by = by
    submission.save(update_fields=["state", "reopened_at", "reopened_by"])
    return submission


@transaction.atomic
@transaction.atomic
def annotation_settings_update(
    *, study: Study, max_topics: int, assignment_mode: str, suggestions: bool = True
) -> AnnotationSettings:
    """Store the study's annotation settings."""
    if max_topics < 1:
        raise ValidationError("An utterance must be allowed at least one topic.")
    if assignment_mode not in AnnotationSettings.AssignmentMode.values:
        raise ValidationError(f"Unknown assignment mode {assignment_mode!r}.")
    mode = AnnotationSettings.AssignmentMode
    switching = (
        selectors.annotation_settings_for(study=study).assignment_mode == mode.EVERYONE
        and assignment_mode == mode.EXPLICIT
    )
    if switching and not selectors.assignment_pairs(study=study):
        # Explicit assignment starts from what was true, every annotator on every monologue,
        # so that nobody loses work by the switch; stored assignments apply again as they were.
        monologue_ids = list(study.monologues.values_list("id", flat=True))
        Assignment.objects.bulk_create(
            Assignment(annotator=user, monologue_id=monologue_id)
            for user in selectors.annotator_users()
            for monologue_id in monologue_ids
        )
    study_settings, _ = AnnotationSettings.objects.update_or_create(
        study=study,
        defaults={
            "max_topics": max_topics,
            "assignment_mode": assignment_mode,
            "suggestions": suggestions,
        },
    )
    return study_settings


@transaction.atomic
def assignments_replace(*, study: Study, pairs: Iterable[tuple[int, int]]) -> list[Assignment]:
    """Make the study's explicit assignments exactly the (annotator id, monologue id) pairs."""
    pairs = set(pairs)
    monologue_ids = set(study.monologues.values_list("id", flat=True))
    annotator_ids = {user.id for user in selectors.annotator_users()}
    for annotator_id, monologue_id in pairs:
        if monologue_id not in monologue_ids:
            raise ValidationError(f"Monologue {monologue_id} is not part of this study.")
        if annotator_id not in annotator_ids:
            raise ValidationError(f"User {annotator_id} is not an annotator.")
    Assignment.objects.filter(monologue__study=study).delete()
    return Assignment.objects.bulk_create(
        Assignment(annotator_id=a, monologue_id=m) for a, m in sorted(pairs)
    )


def _item_check(*, utterance: Utterance, scene_object: SceneObject, status: str) -> None:
    if status not in ("", *LINGUISTIC_STATUSES):
        raise ValidationError(f"Unknown status {status!r}; use N, M or T.")
    if utterance.monologue.study_id != scene_object.study_id:
        raise ValidationError("The object and the utterance belong to different studies.")


def _adjudicate(
    *,
    utterance: Utterance,
    scene_object: SceneObject,
    status: str,
    user: AbstractBaseUser | None,
    note: str = "",
) -> Adjudication:
    Adjudication.objects.filter(
        utterance=utterance, scene_object=scene_object, is_current=True
    ).update(is_current=False)
    return Adjudication.objects.create(
        utterance=utterance,
        scene_object=scene_object,
        status=status,
        decided_by=user,
        note=note,
        is_current=True,
    )


@transaction.atomic
def adjudication_set(
    *,
    utterance: Utterance,
    scene_object: SceneObject,
    status: str,
    user: AbstractBaseUser | None,
    note: str = "",
) -> Adjudication:
    """Record the gold status of an item (empty status withdraws it), keeping the history."""
    _item_check(utterance=utterance, scene_object=scene_object, status=status)
    return _adjudicate(
        utterance=utterance, scene_object=scene_object, status=status, user=user, note=note
    )


@transaction.atomic
def adjudication_accept_majority(*, study: Study, user: AbstractBaseUser | None) -> int:
    """Make the majority label gold for every item without gold; return how many were set."""
    items = selectors.agreement_items(study=study)
    utterances = {
        (u.monologue.slug, u.order): u
        for u in Utterance.objects.filter(monologue__study=study).select_related("monologue")
    }
    objects = {obj.slug: obj for obj in study.scene_objects.all()}
    count = 0
    for item in items:
        if item["gold"] or not item["majority"]:
            continue
        _adjudicate(
            utterance=utterances[(item["monologue"], item["utterance"])],
            scene_object=objects[item["object"]],
            status=item["majority"],
            user=user,
            note="majority",
        )
        count += 1
    return count


@transaction.atomic
def gold_import(
    *,
    study: Study,
    rows: Iterable[Mapping[str, Any] | Sequence[Any]],
    user: AbstractBaseUser | None = None,
) -> int:
    """Store gold statuses from (monologue slug, utterance order, object slug, status) rows."""
    utterances = {
        (u.monologue.slug, u.order): u
        for u in Utterance.objects.filter(monologue__study=study).select_related("monologue")
    }
    objects = {obj.slug: obj for obj in study.scene_objects.all()}
    problems: list[str] = []
    decisions: dict[tuple[int, int], tuple[Utterance, SceneObject, str]] = {}
    for number, row in enumerate(rows, start=1):
        if isinstance(row, Mapping):
            values = [row.get(key) for key in ("monologue", "utterance", "object", "status")]
        else:
            values = list(row)
        if len(values) != 4:
            problems.append(f"row {number}: expected 4 values, got {len(values)}")
            continue
        monologue, order, slug, status = values
        try:
            order = int(order)
        except (TypeError, ValueError):
            problems.append(f"row {number}: utterance {order!r} is not a number")
            continue
        utterance = utterances.get((str(monologue), order))
        if utterance is None:
            problems.append(f"row {number}: no utterance {order} in monologue {monologue!r}")
            continue
        scene_object = objects.get(str(slug))
        if scene_object is None:
            problems.append(f"row {number}: unknown object {slug!r}")
            continue
        if status not in LINGUISTIC_STATUSES:
            problems.append(f"row {number}: status {status!r} is not N, M or T")
            continue
        key = (utterance.id, scene_object.id)
        if key in decisions and decisions[key][2] != status:
            problems.append(f"row {number}: {monologue} {order} {slug} given twice, differently")
            continue
        decisions[key] = (utterance, scene_object, status)
    if problems:
        raise ValidationError(problems)
    current = set(
        Adjudication.objects.filter(utterance__monologue__study=study, is_current=True).values_list(
            "utterance_id", "scene_object_id", "status"
        )
    )
    for utterance, scene_object, status in decisions.values():
        if (utterance.id, scene_object.id, status) in current:
            continue  # the same gold again: importing twice leaves one decision
        _adjudicate(
            utterance=utterance, scene_object=scene_object, status=status, user=user, note="import"
        )
    return len(decisions)


def annotation_settings_copy(*, source: Study, copy: Study) -> None:
    """Give the study copy the annotation settings of source (registered for study_duplicate)."""
    found = AnnotationSettings.objects.filter(study=source).first()
    if found is not None:
        found.pk = None
        found.study = copy
        found.save()
