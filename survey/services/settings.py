"""Writes of a study's survey settings."""

from django.db import transaction

from studies.models import Study
from survey.models import SurveySettings


@transaction.atomic
def survey_settings_ensure(*, study: Study) -> SurveySettings:
    """Return the study's survey settings, creating the defaults the first time."""
    settings, _ = SurveySettings.objects.get_or_create(study=study)
    return settings


@transaction.atomic
def survey_settings_copy(*, source: Study, copy: Study) -> None:
    """Give the study copy the survey settings of source (registered for study_duplicate)."""
    settings = SurveySettings.objects.filter(study=source).first()
    if settings is not None:
        settings.pk = None
        settings.study = copy
        settings.save()


def settings_of(study: Study) -> SurveySettings:
    """Return the settings loaded with the study, or fetch (and create) them."""
    try:
        return study.survey_settings
    except SurveySettings.DoesNotExist:
        return survey_settings_ensure(study=study)
