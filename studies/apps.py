"""App configuration of the study material."""

from django.apps import AppConfig
from django.db.models.signals import post_migrate


class StudiesConfig(AppConfig):
    name = "studies"
    verbose_name = "Study material"

    def ready(self) -> None:
        from studies.roles import researcher_permissions_sync

        # Permissions exist only after every app has migrated, hence post_migrate.
        post_migrate.connect(researcher_permissions_sync, sender=self)
