"""Readiness checks of the annotation set-up, registered with the study's readiness check."""

from django.urls import reverse

from annotator.models import AnnotationSettings, Assignment
from annotator.selectors import annotation_settings_for
from studies.models import Study
from studies.readiness import ERROR, Finding


def annotation_findings(study: Study) -> list[Finding]:
    """Return what keeps the study's monologues from being annotated."""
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
