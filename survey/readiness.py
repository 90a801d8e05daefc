"""Readiness checks of the survey settings, registered with the study's readiness check."""

from django.urls import reverse

from studies.models import Study
from studies.readiness import ERROR, Finding
from survey.audio import AUDIO_CHECK_SUFFIXES, AUDIO_CHECK_WORDS, audio_check_missing
from survey.models import SurveySettings
from survey.rating_selectors import rating_readiness
from survey.screens import screen_files_problems
from survey.selectors.settings import (
    prolific_entry_on,
    screen_out_code_missing,
    survey_settings_for,
)


def settings_url(study: Study) -> str:
    """Return the URL of the study's survey settings page."""
    return reverse("survey:settings", args=[study.slug])


# The codes a Prolific participant may be sent back with, as the settings page names them.
PROLIFIC_CODES = (
    ("prolific_code_valid", "completed"),
    ("prolific_code_excluded", "failed the attention check"),
    ("prolific_code_technical", "technical problem"),
)


def prolific_findings(settings: SurveySettings, url: str) -> list[Finding]:
    """Return what keeps Prolific participants from being sent back with their code."""
    codes = [getattr(settings, field) for field, _ in PROLIFIC_CODES]
    if not prolific_entry_on(settings):
        if not any(codes):
            return []
        return [
            Finding(
                ERROR, "Prolific is set up without a completion URL to send people back to.", url
            )
        ]
    missing = [name for (_, name), code in zip(PROLIFIC_CODES, codes, strict=True) if not code]
    if screen_out_code_missing(settings):
        missing.append("screened out by the headphone test")
    if not missing:
        return []
    return [
        Finding(
            ERROR,
            "Prolific participants would be refused: the Prolific entry is on without its "
            f"completion codes (missing: {', '.join(missing)}). Set them under Survey settings, "
            "or clear the Prolific completion URL if the study does not recruit on Prolific.",
            url,
        )
    ]


def survey_findings(study: Study) -> list[Finding]:
    """Return what keeps the study's survey settings from recruiting participants."""
    settings = survey_settings_for(study=study)
    url = settings_url(study)
    findings = prolific_findings(settings, url)
    missing = audio_check_missing() if settings.audio_check else []
    if missing:
        findings.append(
            Finding(
                ERROR,
                f"The sound check is on, but {len(missing)} of its "
                f"{len(AUDIO_CHECK_WORDS) * len(AUDIO_CHECK_SUFFIXES)} recordings are missing "
                f"({', '.join(missing)}): make them with survey/audio_check/make-audio.sh, or "
                "turn the sound check off under Survey settings.",
                url,
            )
        )
    rating_url = reverse("survey:rating", args=[study.slug])
    findings += [Finding(ERROR, problem, rating_url) for problem in rating_readiness(study=study)]
    problems = screen_files_problems(study=study, settings=settings)
    if problems:
        findings.append(
            Finding(
                ERROR,
                f"The headphone test is on, but its sounds are not ready ({'; '.join(problems)}): "
                "save the survey settings to make them again, or turn the test off.",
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
