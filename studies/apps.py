"""App configuration of the study material."""

from django.apps import AppConfig
from django.db.models.signals import post_migrate


class StudiesConfig(AppConfig):
    name = "studies"
    verbose_name = "Study material"

    def ready(self) -> None:
        from studies.roles import researcher_permissions_sync

        # Each app's permissions are created in its own post_migrate, so the researcher group is
        # brought up to date after every app's, not just this one's.
        post_migrate.connect(researcher_permissions_sync, dispatch_uid="researcher_permissions")

        from studies.readiness import register_check
        from studies.renditions import safari_readiness

        register_check(safari_readiness)
