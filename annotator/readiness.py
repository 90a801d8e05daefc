"""Readiness checks of the annotation set-up, registered with the study's readiness check."""

from django.urls import reverse

from annotator import cue_selectors
from annotator.models import AnnotationSettings, Assignment
from annotator.selectors import annotation_settings_for
from studies.models import Study
from studies.readiness import ERROR, Finding


def annotation_findings(study: Study) -> list[Finding]:
    """Return what keeps the study's monologues from being annotated."""
    return _assignment_findings(study) + _cue_findings(study)


def _cue_findings(study: Study) -> list[Finding]:
    """Return one error per monologue that cues cannot be marked on: no recording with timing."""
    if not cue_selectors.study_has_cue_layer(study=study):
        return []
    return [
        Finding(
            ERROR,
            f"Annotators mark cues, and monologue “{monologue.title}” has no recording with "
            "word timing to mark them on: add its recording and align it.",
            reverse("study-monologue", args=[study.slug, monologue.slug]),
        )
        for monologue in study.monologues.order_by("order").select_related("recording")
        if not cue_selectors.monologue_has_word_timing(monologue=monologue)
    ]


def _assignment_findings(study: Study) -> list[Finding]:
    settings = annotation_settings_for(study=study)
    if settings.assignment_mode != AnnotationSettings.AssignmentMode.EXPLICIT:
        return []
    if Assignment.objects.filter(monologue__study=study).exists():
        return []
    return [
        Finding(
            ERROR,
            "Annotators get only the monologues assigned to them, and none is assigned: "
            "assign monologues or let every annotator annotate every monologue.",
            reverse("annotator:manage", args=[study.slug]),
        )
    ]
