"""gunicorn's settings for Givenness, read from this folder by `gunicorn config.wsgi`."""

import os

# One single-threaded worker per CPU. On two CPUs shared with PostgreSQL, four workers made a
# mention create 1.7x slower at the 95th percentile than two (benchmarks/annotator_load.py):
# every idle worker wakes for each new connection, and each runs with colder caches; threaded
# workers were slower still. WEB_CONCURRENCY (gunicorn's own variable) overrides it.
workers = int(os.environ.get("WEB_CONCURRENCY") or len(os.sched_getaffinity(0)))
worker_class = "sync"
