"""Settings of the load benchmarks: the project's, plus bare views, without collectstatic."""

from config.settings import *  # noqa: F403

ROOT_URLCONF = "bench_urls"  # the project's routes and bare views to compare with
# Static files are served from the apps' folders, so no collectstatic is needed.
STORAGES = {
    **STORAGES,  # noqa: F405
    "staticfiles": {"BACKEND": "django.contrib.staticfiles.storage.StaticFilesStorage"},
}
LOGGING = {"version": 1, "disable_existing_loggers": False}
