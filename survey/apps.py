"""App configuration of the listening survey."""

from django.apps import AppConfig


class SurveyConfig(AppConfig):
    name = "survey"
    verbose_name = "Listening survey"

    def ready(self) -> None:
        from studies.study_services import register_duplicate_copier
        from survey.services import survey_settings_copy

        register_duplicate_copier(survey_settings_copy)
