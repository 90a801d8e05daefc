"""App configuration of the listening survey."""

from django.apps import AppConfig


class SurveyConfig(AppConfig):
    name = "survey"
    verbose_name = "Listening survey"

    def ready(self) -> None:
        from studies.protection import register_guard
        from survey.distractor_guard import distractor_guard

        register_guard(distractor_guard)
