"""Write a monologue's probe points inside utterances (protocol 3, step 21)."""

from django.db import transaction

from studies.models import ProbePoint, Study, Utterance
from studies.protection import MaterialProtected, material_change_record, material_check
from studies.steps import inner_word_ends


class ProbePointRefused(ValueError):
    """A probe point that cannot be placed there; the message says why."""


def _unlocked_study(utterance: Utterance, verb: str) -> Study:
    """Lock the utterance's study; refuse while it is live or collected data name its steps."""
    study = Study.objects.select_for_update().get(pk=utterance.monologue.study_id)
    if study.status == Study.LIVE:
        # Its cells are being filled: a new step would rename every later prefix.
        raise MaterialProtected(
            [
                f"Probe points of {utterance.monologue.title} cannot be {verb} while the study "
                "is live: its condition cells are the prefixes they cut. Close the study first."
            ]
        )
    material_check(study=study, change="probe_points", target=utterance.monologue)
    return study


@transaction.atomic
def probe_point_add(*, utterance: Utterance, offset: int, user=None) -> ProbePoint:
    """Place a probe point in utterance at offset, the end of one of its words but the last."""
    allowed = inner_word_ends(utterance.text)
    if offset not in allowed:
        where = (
            "the end of the utterance is always a probe point"
            if offset == len(utterance.text.rstrip())
            else "a probe point goes at the end of a word inside the utterance"
        )
        raise ProbePointRefused(
            f"Offset {offset} of utterance {utterance.order} of {utterance.monologue.title} is "
            f"not a word's end: {where}."
        )
    study = _unlocked_study(utterance, "added")
    point, created = ProbePoint.objects.get_or_create(utterance=utterance, offset=offset)
    if created:
        word = utterance.text[:offset].split()[-1]
        material_change_record(
            study=study, user=user, what=f"Placed a probe point in {utterance} after {word!r}"
        )
    return point


@transaction.atomic
def probe_point_remove(*, utterance: Utterance, offset: int, user=None) -> None:
    """Remove the probe point at offset of utterance (nothing when there is none)."""
    study = _unlocked_study(utterance, "removed")
    deleted, _ = ProbePoint.objects.filter(utterance=utterance, offset=offset).delete()
    if deleted:
        material_change_record(
            study=study, user=user, what=f"Removed the probe point of {utterance} at {offset}"
        )
