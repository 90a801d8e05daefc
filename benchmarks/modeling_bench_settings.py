"""Settings of the modeling benchmarks: the project's, with static files served without collectstatic."""

from config.settings import *  # noqa: F403

STORAGES = {
    **STORAGES,  # noqa: F405
    "staticfiles": {"BACKEND": "django.contrib.staticfiles.storage.StaticFilesStorage"},
}
LOGGING = {"version": 1, "disable_existing_loggers": False}
ROOT_URLCONF = "bench_urls"  # the project's routes and a bare view to compare with
