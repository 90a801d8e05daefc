"""Server time of the suggestions for one utterance, under gunicorn + PostgreSQL.

Starts gunicorn on a free port of 127.0.0.1 over a dedicated PostgreSQL database (SQLite in a
temporary folder when PostgreSQL cannot be reached), imports the demo study, and gives each of
``--annotators`` annotators the demo's annotator1 links of monologues 1-3 as their own (a
lexicon as an annotator has it three monologues in). Each then opens the utterances of
monologue 4 one by one (``GET .../suggestions/?utterance=ID``, as the page does after a
change), ``--calls`` times, with ``--pace`` seconds between calls. Reports gunicorn's own
request time (%(D)s) and the client round trip at p50/p95/max, and the bare view's for
comparison, and the annotation page's own JS + CSS size.

    .venv/bin/python benchmarks/suggestions_bench.py [--annotators 10] [--calls 50] [--pace 0.2]
"""

import argparse
import http.client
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
    server_env,
    server_times,
)

TARGET_P95_MS = 50.0
PAGE_LIMIT_BYTES = 60 * 1024
BARE = "/bench/bare/"
BARE_READ = "/bench/bare-read/"


def prepare(n_annotators: int) -> dict:
    """Migrate, import the demo, and give every annotator annotator1's first three monologues."""
    import django

    django.setup()
    from django.contrib.auth.models import User
    from django.core.management import call_command

    from annotator.demo import demo_annotations, demo_mentions_create
    from studies.bundles import study_import
    from studies.management.commands.seed_demo import DEMO_BUNDLE
    from studies.models import Study

    call_command("migrate", verbosity=0)
    study = study_import(directory=DEMO_BUNDLE, status=Study.LIVE)
    setup = annotators_at_work(study, n_annotators, "bench-suggest-")
    objects = {o.slug: o.id for o in study.scene_objects.all()}
    target = demo_annotations("ofai-tube")["annotator1"]
    monologues = list(study.monologues.order_by("order").prefetch_related("utterances"))
    for user in User.objects.filter(username__startswith="bench-suggest-"):
        for monologue in monologues[:3]:
            demo_mentions_create(
                annotator=user,
                monologue=monologue,
                mentions=target[monologue.slug],
                objects=objects,
            )
    last = monologues[-1]
    setup["path"] = f"/api/annotator/monologues/{last.id}/suggestions/"
    setup["urls"] = [
        f"{setup['path']}?utterance={pk}"
        for pk in last.utterances.order_by("order").values_list("id", flat=True)
    ]
    # The page's own state call (the user's mentions of the monologue): a floor in kind.
    setup["state"] = f"/api/annotator/monologues/{last.id}/mentions/"
    return setup


def calls(port: int, login: dict, urls: list, n: int, pace: float, errors: list) -> list[float]:
    """GET the urls in turn, n calls over one keep-alive connection; return round trips in ms."""
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    timings = []
    for index in range(n):
        started = time.perf_counter()
        connection.request("GET", urls[index % len(urls)], headers=login)
        response = connection.getresponse()
        payload = response.read()
        timings.append((time.perf_counter() - started) * 1000)
        if response.status != 200:
            errors.append(f"{response.status}: {payload[:200]!r}")
        if pace:
            time.sleep(pace)
    connection.close()
    return timings


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--annotators", type=int, default=10)
    parser.add_argument("--calls", type=int, default=50, help="calls per annotator")
    parser.add_argument("--pace", type=float, default=0.2, help="seconds between one's calls")
    parser.add_argument("--workers", type=int, default=DEPLOYED_WORKERS)
    parser.add_argument(
        "--database", default="givenness_suggestions_bench", help="PostgreSQL database to recreate"
    )
    args = parser.parse_args()

    assets = [
        *sorted((ROOT / "static" / "annotator").glob("*.js")),
        ROOT / "static" / "annotator" / "annotator.css",
    ]
    sizes = {path.name: path.stat().st_size for path in assets}
    total = sum(sizes.values())

    env = server_env(fresh_database(args.database), LOG_LEVEL="WARNING")
    os.environ.update(env)
    sys.path.insert(0, str(ROOT))
    setup = prepare(args.annotators)
    log = Path(tempfile.mkdtemp()) / "access.log"
    errors: list[str] = []
    phases = [
        ("suggestions", setup["path"], setup["urls"], args.calls),
        ("state call", setup["state"], [setup["state"]], args.calls),
        ("one query", BARE_READ, [BARE_READ], 20),
        ("bare view", BARE, [BARE], 20),
    ]
    results = []
    with gunicorn(env, workers=args.workers, timeout=1800, access_log=log) as port:
        # Every worker answers a few of each before anything is measured.
        for _, _, urls, _ in phases:
            for login in setup["logins"][: args.workers * 2]:
                calls(port, login, urls, 4, 0, errors)
        for label, path, urls, n in phases:
            time.sleep(0.5)  # let gunicorn flush the access log
            start = log.stat().st_size
            with ThreadPoolExecutor(args.annotators) as pool:
                futures = [
                    pool.submit(calls, port, login, urls, n, args.pace, errors)
                    for login in setup["logins"]
                ]
                rounds = [t for f in futures for t in f.result()]
            time.sleep(0.5)
            results.append((label, server_times(log, path, "200", start), rounds))

    print(
        f"database: {env['DATABASE_URL'].split('://')[0]}, gunicorn: {args.workers} workers; "
        f"{args.annotators} annotators x {args.calls} calls, {args.pace:g} s apart, "
        f"{len(errors)} errors"
    )
    for label, server_ms, rounds in results:
        print(
            f"{label:>11}: server p50 {percentile(server_ms, 50):6.1f} ms"
            f"  p95 {percentile(server_ms, 95):6.1f} ms  max {max(server_ms):6.1f} ms;"
            f" round trip p95 {percentile(rounds, 95):6.1f} ms"
        )
    print(
        "page assets: "
        + ", ".join(f"{k} {v:,} B" for k, v in sizes.items())
        + f"; total {total:,} B of {PAGE_LIMIT_BYTES:,} B"
    )
    server_ms = results[0][1]
    if errors:
        print("first errors:", *errors[:5], sep="\n  ")
    ok = not errors and percentile(server_ms, 95) < TARGET_P95_MS and total < PAGE_LIMIT_BYTES
    print(f"target p95 < 50 ms server time and page < 60 KB: {'met' if ok else 'NOT met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
