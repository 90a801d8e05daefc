"""gunicorn's settings for Givenness, read from this folder by `gunicorn config.wsgi`."""

import os

# One worker per CPU, each with 4 threads. Alone, a request is answered fastest by a
# single-threaded worker: on two CPUs shared with PostgreSQL, a mention create's p95 was 25 ms
# with 2 sync workers, 37-44 ms with 4 and 52 ms with 2 x 2 threads (benchmarks/annotator_load.py).
# A Prolific launch is another load: a sync worker sits idle while its request waits for
# PostgreSQL or for the CPU, and every other participant waits in the accept queue meanwhile.
# 1,000 arrivals in 60 s, 5-20 s between steps (benchmarks/burst.py, the same hour, a machine
# shared with other work at load average 12-20): round trip p95 20.2 s with 2 sync workers,
# 21.6 s with 4 sync workers, 12.2 s with 2 x 4 threads (p50 6.0 s, 8.8 s and 1.2 s). WEB_CONCURRENCY
# (gunicorn's own variable) and GUNICORN_THREADS override them.
workers = int(os.environ.get("WEB_CONCURRENCY") or len(os.sched_getaffinity(0)))
threads = int(os.environ.get("GUNICORN_THREADS") or 4)
worker_class = "gthread" if threads > 1 else "sync"
# A participant has at most one request open, so a launch needs room for as many connections as
# are waiting at once. A threaded worker takes up to worker_connections (1,000) itself and
# queues them; the rest wait in the kernel's accept queue, raised from gunicorn's 2,048 to
# 4,096, the kernel's ceiling here (net.core.somaxconn): 2 x 1,000 + 4,096 hold 5,000 waiting
# participants with room to spare. BACKLOG overrides it.
backlog = int(os.environ.get("BACKLOG") or 4096)
# Keep-alive stays gunicorn's 2 s: a page's own files follow it within that, and participants
# pause 5-20 s between steps, so a longer one would only hold idle connections (not measured).
