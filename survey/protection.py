"""Guards that refuse material changes which would corrupt a study's survey data."""

from typing import Any

from studies.models import Study
from studies.protection import DUPLICATE_HINT
from studies.steps import monologue_steps
from survey.models import Answer, Participant


def _participants(n: int) -> str:
    return f"{n} participant{'' if n == 1 else 's'}"


def survey_guard(*, study: Study, change: str, target: Any) -> list[str]:
    """Return why change to target would corrupt the study's survey data (empty when it would not)."""
    # A researcher's test runs are never counted, so they do not freeze the material.
    real = Participant.objects.filter(study=study, is_test=False)
    if change in (
        "monologue_delete",
        "monologue_length",
        "utterance_order",
        "utterance_delete",
        "probe_points",
    ):
        monologue = target if change != "utterance_delete" else target.monologue
        n = real.filter(cell__monologue=monologue).count()
        if n:
            what = {
                "monologue_delete": f"Monologue {monologue.title} cannot be deleted",
                "monologue_length": f"The number of utterances of {monologue.title} cannot change",
                "utterance_order": f"The order of the utterances of {monologue.title} cannot change",
                "utterance_delete": (
                    f"Utterance {target.order} of {monologue.title} cannot be deleted"
                ),
                "probe_points": f"The probe points of {monologue.title} cannot change",
            }[change]
            return [
                f"{what}: {_participants(n)} {'was' if n == 1 else 'were'} assigned a prefix "
                f"of it, which would then name other utterances. {DUPLICATE_HINT}"
            ]
    elif change == "utterance_audio":
        # Their answers are to the recording they heard: a new one would speak for them.
        # A cell's prefix counts steps: the utterance is heard from its first step on.
        first = next(
            (
                s.number
                for s in monologue_steps(monologue=target.monologue)
                if s.utterance_id == target.pk
            ),
            target.order,
        )
        n = real.filter(cell__monologue=target.monologue, cell__prefix__gte=first).count()
        if n:
            return [
                f"The audio of utterance {target.order} of {target.monologue.title} cannot "
                f"change: {_participants(n)} heard it before answering. {DUPLICATE_HINT}"
            ]
    elif change == "monologue_recording":
        # A monologue's recording (and its timing) is what its participants heard.
        n = real.filter(cell__monologue=target).count()
        if n:
            return [
                f"The recording of {target.title} cannot change: {_participants(n)} heard it "
                f"before answering. {DUPLICATE_HINT}"
            ]
    elif change in ("object_delete", "object_reslug"):
        # Every answer codes every object of the scene (chosen or not), so any answer holds it.
        n = real.filter(pk__in=Answer.objects.values("participant")).count()
        if n:
            verb = "deleted" if change == "object_delete" else "given another slug"
            return [
                f"Object {target.label} cannot be {verb}: {_participants(n)} answered about "
                f"this scene, and their answers name the objects by slug. {DUPLICATE_HINT}"
            ]
    return []
