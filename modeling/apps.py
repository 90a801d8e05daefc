"""App configuration of model runs, reports and the cognitive-status API."""

from django.apps import AppConfig
from django.db.models.signals import post_migrate


class ModelingConfig(AppConfig):
    name = "modeling"
    verbose_name = "Modeling"

    def ready(self) -> None:
        from studies.roles import researcher_permissions_sync

        # post_migrate runs per app in INSTALLED_APPS order, and modeling's permissions are
        # created after the studies app's sync has run; sync again once they exist.
        post_migrate.connect(researcher_permissions_sync, sender=self)
