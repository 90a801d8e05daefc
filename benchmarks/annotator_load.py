"""Load benchmark of mention creation: concurrent annotators against gunicorn + PostgreSQL.

Starts gunicorn on a free port of 127.0.0.1 over a dedicated PostgreSQL database (dropped and
created afresh; SQLite in a temporary folder when PostgreSQL cannot be reached), imports the
demo study, logs ``--annotators`` annotators in (a session and a CSRF token each, as the
annotation page has), and lets each of them create ``--mentions`` mentions (one word each,
linked to an object), all at once: as fast as the server answers, or with ``--pace`` seconds
between one annotator's changes (a person working). Reports the server time of mention
creation (gunicorn's own request time, %(D)s) and the client round trip at p50/p95/max, and
the annotation page's own JS + CSS size.

    .venv/bin/python benchmarks/annotator_load.py [--annotators 20] [--mentions 100] [--workers N]
        [--pace 1.0]
"""

import argparse
import http.client
import json
import os
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from serving import (
    DEPLOYED_WORKERS,
    ROOT,
    annotators_at_work,
    fresh_database,
    gunicorn,
    percentile,
    server_times,
)

TARGET_P95_MS = 30.0
PAGE_ASSETS = [
    "annotate.js",
    "spans.js",
    "sync.js",
    "panel.js",
    "offsets.js",
    "suggestions.js",
    "annotator.css",
]
PAGE_LIMIT_BYTES = 60 * 1024
# The same annotators then call a bare view at the same pace: what the server and this load
# generator cost without any work, measured in the same run.
BARE = "/bench/bare/"
BARE_CALLS = 20


def prepare(n_annotators: int) -> dict:
    """Migrate, import the demo study and log annotators in (in this process)."""
    import django

    django.setup()
    from django.core.management import call_command

    from studies.bundles import study_import
    from studies.management.commands.seed_demo import DEMO_BUNDLE

    call_command("migrate", verbosity=0)
    study = study_import(directory=DEMO_BUNDLE)
    return annotators_at_work(study, n_annotators, "bench-annotator-")


def annotate(
    port: int, login: dict, words: list, objects: list, n: int, errors: list, pace: float = 0.0
) -> list[float]:
    """Create n one-word mentions over a keep-alive connection; return round trips in ms."""
    if pace:
        # Spread the annotators' first changes over one pace interval, as people would.
        time.sleep(pace * (hash(login["Cookie"]) % 1000) / 1000)
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    headers = {
        "Host": f"127.0.0.1:{port}",
        **login,
        "Content-Type": "application/json",
    }
    timings = []
    for index in range(n):
        utterance, start, end, text = words[index % len(words)]
        if index >= len(words):
            errors.append("more mentions requested than words in the demo study")
            break
        body = json.dumps(
            {
                "utterance": utterance,
                "start": start,
                "end": end,
                "text": text,
                "objects": [objects[index % len(objects)]],
                "is_topic": index % 5 == 0,
            }
        )
        started = time.perf_counter()
        connection.request("POST", "/api/annotator/mentions/", body=body, headers=headers)
        response = connection.getresponse()
        payload = response.read()
        timings.append((time.perf_counter() - started) * 1000)
        if response.status != 201:
            errors.append(f"{response.status}: {payload[:200]!r}")
        if pace:
            time.sleep(pace)
    connection.close()
    return timings


def bare_calls(port: int, login: dict, n: int, pace: float) -> list[float]:
    """GET the bare view n times at the annotators' pace; return round trips in ms."""
    if pace:
        time.sleep(pace * (hash(login["Cookie"]) % 1000) / 1000)
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    timings = []
    for _ in range(n):
        started = time.perf_counter()
        connection.request("GET", BARE, headers=login)
        response = connection.getresponse()
        response.read()
        timings.append((time.perf_counter() - started) * 1000)
        assert response.status == 200, response.status
        if pace:
            time.sleep(pace)
    connection.close()
    return timings


def warm_up(port: int, login: dict, words: list, objects: list, workers: int) -> None:
    """Let another annotator create mentions first, so no worker's first create is measured."""
    headers = {**login, "Content-Type": "application/json"}

    def create(index: int) -> None:
        utterance, start, end, text = words[index]
        body = json.dumps(
            {"utterance": utterance, "start": start, "end": end, "text": text, "objects": objects}
        )
        # A new connection per request lets every sync worker accept some of them.
        connection = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
        connection.request("POST", "/api/annotator/mentions/", body=body, headers=headers)
        assert connection.getresponse().status == 201
        connection.close()

    with ThreadPoolExecutor(workers) as pool:
        list(pool.map(create, range(workers * 8)))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--annotators", type=int, default=20)
    parser.add_argument("--mentions", type=int, default=100, help="mentions per annotator")
    parser.add_argument(
        "--workers", type=int, default=DEPLOYED_WORKERS, help="gunicorn worker processes"
    )
    parser.add_argument(
        "--threads", type=int, default=1, help="threads per worker (1: sync workers)"
    )
    parser.add_argument(
        "--pace", type=float, default=0.0, help="seconds between one annotator's changes"
    )
    args = parser.parse_args()

    sizes = {name: (ROOT / "static" / "annotator" / name).stat().st_size for name in PAGE_ASSETS}
    total = sum(sizes.values())

    env = {
        **os.environ,
        "DATABASE_URL": fresh_database("givenness_annotator_bench"),
        "DEBUG": "0",
        "SECRET_KEY": "benchmark-only-secret-key-not-for-any-deployment-0123456789",
        "SECURE_SSL_REDIRECT": "0",
        "SESSION_COOKIE_SECURE": "0",
        "CSRF_COOKIE_SECURE": "0",
        "ALLOWED_HOSTS": "127.0.0.1",
        "CONN_MAX_AGE": "60",
        "LOG_LEVEL": "WARNING",
        "DJANGO_SETTINGS_MODULE": "bench_settings",
        "PYTHONPATH": os.pathsep.join([str(ROOT), str(Path(__file__).resolve().parent)]),
    }
    os.environ.update(env)
    sys.path.insert(0, str(ROOT))
    setup = prepare(args.annotators + 1)
    warm_login = setup["logins"].pop()

    log = Path(tempfile.mkdtemp()) / "access.log"
    with gunicorn(
        env, workers=args.workers, threads=args.threads, timeout=1800, access_log=log
    ) as port:
        warm_up(port, warm_login, setup["words"], setup["objects"][:1], args.workers)
        time.sleep(0.5)  # let gunicorn flush the warm-up's access log lines
        log_start = log.stat().st_size
        errors: list[str] = []
        started = time.perf_counter()
        with ThreadPoolExecutor(args.annotators) as pool:
            futures = [
                pool.submit(
                    annotate,
                    port,
                    login,
                    setup["words"],
                    setup["objects"],
                    args.mentions,
                    errors,
                    args.pace,
                )
                for login in setup["logins"]
            ]
            rounds = [t for f in futures for t in f.result()]
        elapsed = time.perf_counter() - started
        time.sleep(0.5)  # let gunicorn flush its access log
        bare_start = log.stat().st_size
        with ThreadPoolExecutor(args.annotators) as pool:
            futures = [
                pool.submit(bare_calls, port, login, BARE_CALLS, args.pace)
                for login in setup["logins"]
            ]
            bare_rounds = [t for f in futures for t in f.result()]
        time.sleep(0.5)

    server_ms = server_times(log, "/api/annotator/mentions/", "201", log_start, bare_start)
    bare_ms = server_times(log, BARE, start=bare_start)
    print(
        f"database: {env['DATABASE_URL'].split('://')[0]}, gunicorn: {args.workers} workers x "
        f"{args.threads} threads, "
        + (f"{args.pace:g} s between an annotator's changes" if args.pace else "no think time")
    )
    print(
        f"{args.annotators} annotators x {args.mentions} mentions = {len(rounds)} creates "
        f"in {elapsed:.1f} s ({len(rounds) / elapsed:.0f}/s), {len(errors)} errors"
    )
    for label, values in (
        ("server time", server_ms),
        ("round trip", rounds),
        ("bare server", bare_ms),
        ("bare round", bare_rounds),
    ):
        print(
            f"{label:>11}: p50 {percentile(values, 50):6.1f} ms  p95 {percentile(values, 95):6.1f} ms"
            f"  max {max(values):6.1f} ms"
        )
    print(
        "page assets: "
        + ", ".join(f"{k} {v:,} B" for k, v in sizes.items())
        + f"; total {total:,} B of {PAGE_LIMIT_BYTES:,} B"
    )
    if errors:
        print("first errors:", *errors[:5], sep="\n  ")
    p95 = percentile(server_ms, 95)
    ok = not errors and p95 < TARGET_P95_MS and total < PAGE_LIMIT_BYTES
    print(
        f"target p95 < {TARGET_P95_MS:.0f} ms server time and page < 60 KB: {'met' if ok else 'NOT met'}"
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
