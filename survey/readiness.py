"""Readiness checks of the survey settings, registered with the study's readiness check."""

from django.urls import reverse

from studies.models import Study
from studies.readiness import ERROR, WARNING, Finding
from survey.models import PROLIFIC_COMPLETE_URL, SurveySettings
from survey.selectors import survey_settings_for


def settings_url(study: Study) -> str:
    """Return the URL of the study's survey settings page."""
    return reverse("survey:settings", args=[study.slug])


def prolific_chosen(settings: SurveySettings) -> bool:
    """Return whether the study is set up for Prolific (any code, or a completion URL of its own)."""
    return bool(
        settings.prolific_code_valid
        or settings.prolific_code_excluded
        or settings.prolific_code_technical
        or settings.prolific_completion_url != PROLIFIC_COMPLETE_URL
    )


def survey_findings(study: Study) -> list[Finding]:
    """Return what keeps the study's survey settings from recruiting participants."""
    settings = survey_settings_for(study=study)
    url = settings_url(study)
    findings = []
    if prolific_chosen(settings):
        if not settings.prolific_completion_url:
            findings.append(
                Finding(
                    ERROR,
                    "Prolific is set up without a completion URL to send people back to.",
                    url,
                )
            )
        if not settings.prolific_code_valid:
            findings.append(
                Finding(
                    ERROR,
                    "Prolific is set up without a completion code: Prolific participants would "
                    "be refused.",
                    url,
                )
            )
        elif not settings.prolific_code_technical:
            findings.append(
                Finding(
                    WARNING,
                    'Prolific has no "technical problem" code: participants whose audio cannot '
                    "be played are asked to return the study on Prolific.",
                    url,
                )
            )
    # Every cell shares the study's target; the database keeps it at 1 or more, settings made
    # in memory (or a future per-cell target) are checked here all the same.
    if settings.target_per_cell < 1:
        findings.append(
            Finding(ERROR, "Every cell has a target of 0: no participant would be assigned.", url)
        )
    return findings
