"""App configuration of mention annotation."""

from django.apps import AppConfig


class AnnotatorConfig(AppConfig):
    name = "annotator"
    verbose_name = "Annotation"

    def ready(self) -> None:
        from annotator.services import annotation_settings_copy
        from studies.study_services import register_duplicate_copier

        register_duplicate_copier(annotation_settings_copy)
