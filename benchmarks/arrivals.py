"""Simultaneous arrivals: N participants consent in the same instant; check cells and reservations.

Starts gunicorn (the deployment's worker count, DEBUG off) on a free port of 127.0.0.1 over a
fresh PostgreSQL database with the demo study (benchmarks/survey_load.py's set-up), lets
``--arrivals`` participants open the study link, then releases all of their consent POSTs at
once (a barrier), and checks in the database that

- every participant whose consent was answered with a redirect has exactly one participant row,
  and that row holds one reservation (a cell and a reservation deadline); no other row exists;
- the active cells are balanced: the reservations per cell differ by at most one.

Repeats for ``--rounds`` rounds (the balance is checked over every reservation so far). Exits 1
if a check fails. Loopback only, bounded: one request per participant and step, 60 s timeouts.

    .venv/bin/python benchmarks/arrivals.py [--arrivals 200] [--rounds 1] [--workers N]
"""

import argparse
import os
import sys
import threading
import time
from collections import Counter, defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from serving import DEPLOYED_WORKERS, ROOT, gunicorn, percentile, server_env
from survey_load import CSRF_RE, ENTRY_RE, Client, location, setup_database

SLUG = "ofai-tube"


def arrive(port: int, n: int, barrier: threading.Barrier, results: dict, timings) -> None:
    """Open the study link, wait at the barrier with everyone else, then consent."""
    client = Client(port, timings)
    status, _, page = client.request("entry", "GET", f"/s/{SLUG}/?PROLIFIC_PID=arrival{n}")
    assert status == 200, (status, page[:200])
    csrf, signed = CSRF_RE.search(page).group(1), ENTRY_RE.search(page).group(1)
    client.connection.close()
    barrier.wait(timeout=120)
    status, headers, _ = client.post_form(
        "consent",
        f"/s/{SLUG}/consent/",
        [("csrfmiddlewaretoken", csrf), ("entry", signed), ("decision", "agree")],
    )
    results[n] = (status, location(headers))
    client.connection.close()


def check(expected: set[str]) -> list[str]:
    """Return the problems found in the database: reservations and cell balance."""
    from django.db import connections

    from survey.models import Cell, Participant

    problems = []
    rows = list(
        Participant.objects.filter(study__slug=SLUG, worker_id__startswith="arrival").values(
            "worker_id", "cell_id", "reserved_until", "state"
        )
    )
    per_worker = Counter(row["worker_id"] for row in rows)
    for worker, count in per_worker.items():
        if count != 1:
            problems.append(f"{worker}: {count} participant rows")
    missing = expected - set(per_worker)
    unexpected = set(per_worker) - expected
    if missing:
        problems.append(
            f"{len(missing)} acknowledged participants have no row: {sorted(missing)[:5]}"
        )
    if unexpected:
        problems.append(f"{len(unexpected)} rows without an acknowledged consent")
    unreserved = [r["worker_id"] for r in rows if r["cell_id"] is None or not r["reserved_until"]]
    if unreserved:
        problems.append(f"{len(unreserved)} participants without a reservation")
    cells = list(Cell.objects.filter(study__slug=SLUG, active=True).values_list("pk", flat=True))
    load = Counter(r["cell_id"] for r in rows if r["cell_id"] is not None)
    counts = [load.get(cell, 0) for cell in cells]
    spread = max(counts) - min(counts)
    print(
        f"{len(rows)} participants, {len(cells)} active cells: reservations per cell "
        f"min {min(counts)}, max {max(counts)} (max - min = {spread}); "
        f"states {dict(Counter(r['state'] for r in rows))}"
    )
    if spread > 1:
        problems.append(f"cells unbalanced: max - min = {spread} ({counts})")
    connections.close_all()
    return problems


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--arrivals", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=1)
    parser.add_argument("--workers", type=int, default=DEPLOYED_WORKERS, help="gunicorn workers")
    parser.add_argument(
        "--database-url", default="postgres://postgres@127.0.0.1:5432/givenness_arrivals_bench"
    )
    args = parser.parse_args()
    env = server_env(args.database_url)
    os.environ.update({k: env[k] for k in ("DATABASE_URL", "DJANGO_SETTINGS_MODULE", "DEBUG")})
    os.environ.update({k: env[k] for k in ("SECRET_KEY", "ALLOWED_HOSTS")})
    sys.path[:0] = [str(ROOT), str(ROOT / "benchmarks")]
    print(f"Setting up {args.database_url} ...", flush=True)
    setup_database(args.database_url)

    failures = []
    acknowledged: set[str] = set()
    with gunicorn(env, workers=args.workers, threads=1, timeout=900) as port:
        print(f"gunicorn on 127.0.0.1:{port}: {args.workers} sync workers", flush=True)
        for round_ in range(args.rounds):
            barrier = threading.Barrier(args.arrivals)
            results: dict[int, tuple[int, str]] = {}
            timings: dict[str, list[float]] = defaultdict(list)
            first = round_ * args.arrivals
            threads = [
                threading.Thread(target=arrive, args=(port, first + i, barrier, results, timings))
                for i in range(args.arrivals)
            ]
            started = time.perf_counter()
            for thread in threads:
                thread.start()
            for thread in threads:
                thread.join(180)
            elapsed = time.perf_counter() - started
            statuses = Counter(status for status, _ in results.values())
            consent = timings["consent"]
            print(
                f"round {round_ + 1}: {len(results)} of {args.arrivals} consents answered in "
                f"{elapsed:.1f} s, statuses {dict(statuses)}; consent round trip p50 "
                f"{percentile(consent, 50):.0f} ms, p95 {percentile(consent, 95):.0f} ms, "
                f"max {max(consent):.0f} ms"
            )
            acknowledged |= {
                f"arrival{n}"
                for n, (status, where) in results.items()
                if status == 302 and "/p/" in where
            }
            if len(results) != args.arrivals or set(statuses) != {302}:
                failures.append(f"round {round_ + 1}: not every consent was redirected")
            failures += check(acknowledged)
    for failure in failures:
        print(f"FAILED: {failure}")
    print("all checks passed" if not failures else f"{len(failures)} checks failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
