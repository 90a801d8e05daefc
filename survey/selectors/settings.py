"""Reads of a study's survey set-up: its settings, Prolific's codes, whether participants may enter."""

from django.db.models import Exists, OuterRef

from studies.models import SceneObject, Study, Utterance
from survey.models import (
    SCREENS_OF,
    SurveySettings,
)


def survey_settings_for(*, study: Study) -> SurveySettings:
    """Return the study's survey settings (unsaved defaults when none were stored yet)."""
    try:
        return study.survey_settings
    except SurveySettings.DoesNotExist:
        return SurveySettings(study=study)


def prolific_entry_on(settings: SurveySettings) -> bool:
    """Return whether the study takes Prolific participants: it has a completion URL for them."""
    return bool(settings.prolific_completion_url)


def screen_out_code_missing(settings: SurveySettings) -> bool:
    """Return whether a headphone test is on, screening out, without Prolific's screen-out code."""
    return (
        bool(SCREENS_OF[settings.headphone_screen])
        and settings.screen_fail == SurveySettings.ScreenFail.SCREEN_OUT
        and not settings.prolific_code_screened_out
    )


def prolific_codes_missing(*, settings: SurveySettings) -> bool:
    """Return whether a Prolific participant could end without a code, so entries are refused."""
    return not settings.prolific_code_valid or screen_out_code_missing(settings)


def prolific_warnings(*, settings: SurveySettings) -> list[str]:
    """Return what the researcher must know about the study's Prolific set-up (empty when none)."""
    if not prolific_entry_on(settings):
        return []
    if screen_out_code_missing(settings):
        return [
            "Prolific participants are refused: the headphone test screens out, and this study "
            "has no Prolific screen-out code."
        ]
    if prolific_codes_missing(settings=settings):
        return ["Prolific participants are refused: this study has no Prolific completion codes."]
    if not settings.prolific_code_technical:
        return [
            'This study has no Prolific "technical problem" code: Prolific participants whose '
            "audio cannot be played are asked to return the study on Prolific."
        ]
    return []


def study_for_participants(*, slug: str) -> Study | None:
    """Return the study slug with its scene, settings and readiness in one query, or None."""
    return (
        Study.objects.select_related("scene", "survey_settings")
        .annotate(
            has_objects=Exists(SceneObject.objects.filter(study=OuterRef("pk"))),
            has_utterances=Exists(Utterance.objects.filter(monologue__study=OuterRef("pk"))),
        )
        .filter(slug=slug)
        .first()
    )


def study_problems(*, study: Study) -> list[str]:
    """Return why participants cannot take part in study yet (empty when it is ready)."""
    # A study from study_for_participants knows its readiness; any other asks the database.
    has_objects = getattr(study, "has_objects", None)
    if has_objects is None:
        has_objects = study.scene_objects.exists()
    has_utterances = getattr(study, "has_utterances", None)
    if has_utterances is None:
        has_utterances = Utterance.objects.filter(monologue__study=study).exists()
    problems = []
    if not hasattr(study, "scene"):
        problems.append("the study has no scene")
    if not has_objects:
        problems.append("the scene has no objects")
    if not has_utterances:
        problems.append("the study has no monologue with utterances")
    return problems
