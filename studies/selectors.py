"""Read queries over the study material."""

from django.contrib.auth.models import AbstractBaseUser, AnonymousUser
from django.db.models import Count, QuerySet

from core.roles import is_researcher
from studies.access import studies_for
from studies.models import Monologue, Recording, Study, StudyChange, StudyMembership


def study_list(*, user: AbstractBaseUser | AnonymousUser) -> QuerySet[Study]:
    """Return the studies user's home page lists, with their numbers of objects and monologues.

    A researcher's own (superusers: all); an annotator's page lists every study, whose
    monologues the annotator's pages then narrow to the ones assigned to them.
    """
    studies = studies_for(user) if is_researcher(user) else Study.objects.all()
    return studies.annotate(
        n_objects=Count("scene_objects", distinct=True),
        n_monologues=Count("monologues", distinct=True),
    ).order_by("slug")


def study_changes(*, study: Study, limit: int = 10) -> list[StudyChange]:
    """Return the study's latest recorded changes, newest first, with who made them."""
    return list(study.changes.select_related("user").order_by("-at", "-id")[:limit])


def study_members(*, study: Study) -> list[StudyMembership]:
    """Return study's members, the owner first, then by username."""
    order = {StudyMembership.OWNER: 0, StudyMembership.RESEARCHER: 1, StudyMembership.ANALYST: 2}
    members = study.memberships.select_related("user")
    return sorted(members, key=lambda m: (order[m.role], m.user.get_username()))


def monologue_timing(*, monologue: Monologue) -> dict | None:
    """Return the monologue's recording and its words' times per utterance, or None without any."""
    recording = Recording.objects.filter(monologue=monologue).first()
    if recording is None:
        return None
    utterances = []
    timed = False
    for utterance in monologue.utterances.order_by("order").prefetch_related("words"):
        words = []
        for word in sorted(utterance.words.all(), key=lambda w: w.index):
            timed = timed or word.start_seconds is not None
            words.append(
                {
                    "id": word.pk,
                    "index": word.index,
                    "text": word.text,
                    "charStart": word.char_start,
                    "charEnd": word.char_end,
                    "start": word.start_seconds,
                    "end": word.end_seconds,
                    "startCorrected": word.start_corrected,
                    "endCorrected": word.end_corrected,
                }
            )
        utterances.append(
            {
                "id": utterance.pk,
                "order": utterance.order,
                "text": utterance.text,
                "start": utterance.start_seconds,
                "end": utterance.end_seconds,
                "words": words,
            }
        )
    if not timed:
        return None
    return {
        "recording": {
            "url": recording.file.url,
            "kind": recording.kind,
            "duration": recording.duration_seconds,
        },
        "utterances": utterances,
    }
