"""Guards that refuse material changes which would corrupt a study's annotations."""

from typing import Any

from django.db.models import QuerySet

from annotator.models import Adjudication, Cue, Mention, Submission
from studies.models import Study
from studies.protection import DUPLICATE_HINT

_MENTION_WORDS = ("mention", "mentions")


def _count(n: int, one: str, many: str) -> str:
    return f"{n} {one if n == 1 else many}"


def _mentions(**where: Any) -> int:
    return Mention.objects.filter(**where).count()


def _holders(others: QuerySet, otherwise: str, words: tuple[str, str], **mentions: Any) -> str:
    """Name what holds the target: the mentions that match, else others, else nothing."""
    n = _mentions(**mentions)
    if n:
        return _count(n, *words)
    return otherwise if others.exists() else ""


def annotation_guard(*, study: Study, change: str, target: Any) -> list[str]:
    """Return why change to target would corrupt the study's annotations (empty when it would not)."""
    reason = _refusal(change, target) or _cue_refusal(change, target)
    return [f"{reason} {DUPLICATE_HINT}"] if reason else []


def _cue_refusal(change: str, target: Any) -> str:
    """Return why change to target is refused for the cues marked on it, or an empty string."""
    if change == "monologue_delete":
        n = Cue.objects.filter(source__monologue=target).count()
        if n:
            return f"Monologue {target.title} cannot be deleted: it has {_count(n, 'cue', 'cues')}."
    elif change in ("object_delete", "object_reslug"):
        n = Cue.objects.filter(scene_object=target).count()
        if n:
            verb = "deleted" if change == "object_delete" else "given another slug"
            what = _count(n, "cue points", "cues point")
            return f"Object {target.label} cannot be {verb}: {what} at it."
    return ""


def _refusal(change: str, target: Any) -> str:
    """Return why change to target is refused, or an empty string when it is not."""
    if change == "utterance_text":
        n = _mentions(utterance=target)
        if n:
            return (
                f"The text of utterance {target.order} of {target.monologue.title} cannot change: "
                f"{_count(n, 'mention marks', 'mentions mark')} spans of it by their character "
                "positions."
            )
    elif change == "utterance_order":
        # Topics are marked in the discourse as it was read: a new order is another monologue.
        n = _mentions(utterance__monologue=target)
        if n:
            return (
                f"The order of the utterances of {target.title} cannot change: "
                f"{_count(n, 'mention was', 'mentions were')} made reading them in this order."
            )
    elif change == "utterance_delete":
        gold = Adjudication.objects.filter(utterance=target)
        if what := _holders(gold, "adjudicated statuses", _MENTION_WORDS, utterance=target):
            where = f"Utterance {target.order} of {target.monologue.title}"
            return f"{where} cannot be deleted: it has {what}."
    elif change == "monologue_delete":
        submitted = Submission.objects.filter(monologue=target)
        what = _holders(
            submitted, "annotators' submissions", _MENTION_WORDS, utterance__monologue=target
        )
        if what:
            return f"Monologue {target.title} cannot be deleted: it has {what}."
    elif change in ("object_delete", "object_reslug"):
        gold = Adjudication.objects.filter(scene_object=target)
        words = ("mention links", "mentions link")
        if what := _holders(gold, "adjudicated statuses name", words, objects_linked=target):
            verb = "deleted" if change == "object_delete" else "given another slug"
            return f"Object {target.label} cannot be {verb}: {what} it."
    return ""
