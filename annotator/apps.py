"""App configuration of mention annotation."""

from django.apps import AppConfig


class AnnotatorConfig(AppConfig):
    name = "annotator"
    verbose_name = "Annotation"

    def ready(self) -> None:
        from annotator.cues import cue_kinds_copy
        from annotator.protection import annotation_guard
        from annotator.readiness import annotation_findings
        from annotator.services import annotation_settings_copy
        from studies.protection import register_guard
        from studies.readiness import register_check
        from studies.study_services import register_duplicate_copier

        # studies may not import annotator, so annotator hands it what only annotator knows.
        register_guard(annotation_guard)
        register_check(annotation_findings)
        register_duplicate_copier(annotation_settings_copy)
        # After the settings' copy, which the cue annotators are added to.
        register_duplicate_copier(cue_kinds_copy)
