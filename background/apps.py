"""App configuration of the background tasks' queue (a django-tasks backend in the database)."""

from django.apps import AppConfig


class BackgroundConfig(AppConfig):
    name = "background"
    verbose_name = "Background tasks"
