"""Settings of the survey load benchmark: the project's settings plus a bare JSON view's URLconf."""

from config.settings import *  # noqa: F403

ROOT_URLCONF = "bench_urls"
# The benchmark serves no static files and runs without collectstatic.
STORAGES = {
    **STORAGES,  # noqa: F405
    "staticfiles": {"BACKEND": "django.contrib.staticfiles.storage.StaticFilesStorage"},
}
LOGGING = {"version": 1, "disable_existing_loggers": False}
