"""App configuration of what every app uses."""

from django.apps import AppConfig
from django.db.models.signals import post_migrate


class CoreConfig(AppConfig):
    name = "core"
    verbose_name = "Core"

    def ready(self) -> None:
        from core.roles import researcher_permissions_sync

        # Each app's permissions are created in its own post_migrate, so the researcher group is
        # brought up to date after every app's, not just this one's.
        post_migrate.connect(researcher_permissions_sync, dispatch_uid="researcher_permissions")
