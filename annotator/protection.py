"""Guards that refuse material changes which would corrupt a study's annotations."""

from typing import Any

from annotator.models import Adjudication, Mention, Submission
from studies.models import Study
from studies.protection import DUPLICATE_HINT


def _count(n: int, one: str, many: str) -> str:
    return f"{n} {one if n == 1 else many}"


def annotation_guard(*, study: Study, change: str, target: Any) -> list[str]:
    """Return why change to target would corrupt the study's annotations (empty when it would not)."""
    if change == "utterance_text":
        n = Mention.objects.filter(utterance=target).count()
        if n:
            return [
                f"The text of utterance {target.order} of {target.monologue.title} cannot change: "
                f"{_count(n, 'mention marks', 'mentions mark')} spans of it by their character "
                f"positions. {DUPLICATE_HINT}"
            ]
    elif change == "utterance_delete":
        n = Mention.objects.filter(utterance=target).count()
        gold = Adjudication.objects.filter(utterance=target).exists()
        if n or gold:
            what = _count(n, "mention", "mentions") if n else "adjudicated statuses"
            return [
                f"Utterance {target.order} of {target.monologue.title} cannot be deleted: it has "
                f"{what}. {DUPLICATE_HINT}"
            ]
    elif change == "utterance_order":
        # Topics are marked in the discourse as it was read: a new order is another monologue.
        n = Mention.objects.filter(utterance__monologue=target).count()
        if n:
            return [
                f"The order of the utterances of {target.title} cannot change: "
                f"{_count(n, 'mention was', 'mentions were')} made reading them in this order. "
                f"{DUPLICATE_HINT}"
            ]
    elif change == "monologue_delete":
        n = Mention.objects.filter(utterance__monologue=target).count()
        submitted = Submission.objects.filter(monologue=target).exists()
        if n or submitted:
            what = _count(n, "mention", "mentions") if n else "annotators' submissions"
            return [f"Monologue {target.title} cannot be deleted: it has {what}. {DUPLICATE_HINT}"]
    elif change in ("object_delete", "object_reslug"):
        n = Mention.objects.filter(objects_linked=target).count()
        gold = Adjudication.objects.filter(scene_object=target).exists()
        if n or gold:
            verb = "deleted" if change == "object_delete" else "given another slug"
            what = _count(n, "mention links", "mentions link") if n else "adjudicated statuses name"
            return [f"Object {target.label} cannot be {verb}: {what} it. {DUPLICATE_HINT}"]
    return []
