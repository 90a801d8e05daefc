"""App configuration of the listening survey."""

from django.apps import AppConfig


class SurveyConfig(AppConfig):
    name = "survey"
    verbose_name = "Listening survey"

    def ready(self) -> None:
        from studies.protection import register_guard
        from studies.readiness import register_check
        from studies.study_services import register_duplicate_copier
        from survey.distractor_guard import distractor_guard
        from survey.protection import survey_guard
        from survey.readiness import survey_findings
        from survey.services.screening import screen_stimuli_copy
        from survey.services.settings import survey_settings_copy

        # studies may not import survey, so survey hands it what only survey knows.
        register_guard(survey_guard)
        register_guard(distractor_guard)
        register_check(survey_findings)
        register_duplicate_copier(survey_settings_copy)
        # After the settings: the copy's screening sounds follow its copied setting.
        register_duplicate_copier(screen_stimuli_copy)
