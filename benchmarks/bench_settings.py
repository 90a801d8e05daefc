"""Settings of the load benchmarks: the project's, plus bare views, without collectstatic."""

import os

# One token drives every simulated robot and one address every simulated participant: the
# throttles still run, and cost what they cost, at rates no benchmark reaches.
for _name in ("THROTTLE_API_ANON", "THROTTLE_API_USER"):
    os.environ.setdefault(_name, "100000/second")
os.environ.setdefault("THROTTLE_PARTICIPANT_ENTRY", "100000/hour")

from config.settings import *  # noqa: E402, F403

ROOT_URLCONF = "bench_urls"  # the project's routes and bare views to compare with
# Static files are served from the apps' folders, so no collectstatic is needed.
STORAGES = {
    **STORAGES,  # noqa: F405
    "staticfiles": {"BACKEND": "django.contrib.staticfiles.storage.StaticFilesStorage"},
}
LOGGING = {"version": 1, "disable_existing_loggers": False}

# BENCH_NO_THROTTLE=1 turns the API throttles off, to measure what they cost (A/B, same study).
if os.environ.get("BENCH_NO_THROTTLE"):
    REST_FRAMEWORK = {**REST_FRAMEWORK, "DEFAULT_THROTTLE_CLASSES": []}  # noqa: F405
