"""App configuration of the study material."""

from django.apps import AppConfig


class StudiesConfig(AppConfig):
    name = "studies"
    verbose_name = "Study material"

    def ready(self) -> None:
        from studies.readiness import register_check
        from studies.renditions import safari_readiness

        register_check(safari_readiness)
