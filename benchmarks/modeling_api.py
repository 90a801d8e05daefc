"""Benchmark of POST /api/engine/observe: 20 objects, many concurrent robots, against gunicorn.

Usage: .venv/bin/python benchmarks/modeling_api.py [--clients 50] [--requests 4000]
[--rate 2] [--seconds 20] [--workers N] [--threads 1] [--database-url URL]. A fresh
PostgreSQL database (SQLite if PostgreSQL cannot be reached, or the given one) gets a simulated
20-object study and a run; gunicorn is started on 127.0.0.1 and stopped at the end.

Two loads are measured: saturation (every client sends its next call as soon as the previous
one is answered, so latency is mostly queueing behind the other 49) and paced (each client
calls at a robot's pace, --rate calls per second, as a robot observes once per utterance).
The paced load is repeated against two floors on the same server: a bare view (what the server
and the load generator cost without any work) and a view making one ORM query (what any call
that checks its token in the database costs at least).
"""

import argparse
import http.client
import random
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from modeling_server import observe_body, prepare
from serving import DEPLOYED_WORKERS, fresh_database, gunicorn, percentile, server_times

OBSERVE = "/api/engine/observe"
BARE = "/bench/bare/"  # a constant JSON answer: what the server and this client cost alone
BARE_READ = "/bench/bare-read/"  # one ORM query, then a constant answer


def client(
    port: int,
    token: str,
    bodies: list[bytes],
    latencies: list[float],
    errors: list[str],
    rate: float | None = None,
    phase: float = 0.0,
    path: str = OBSERVE,
):
    """Send bodies one after another, or with rate on a fixed schedule of calls per second.

    With another path than OBSERVE, GET it instead (the bodies only set the number of calls).
    """
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    headers = {"Authorization": f"Token {token}", "Content-Type": "application/json"}
    start = time.perf_counter() + phase
    for k, body in enumerate(bodies):
        if rate:
            delay = start + k / rate - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
        started = time.perf_counter()
        if path != OBSERVE:
            connection.request("GET", path)
        else:
            connection.request("POST", path, body=body, headers=headers)
        response = connection.getresponse()
        data = response.read()
        latencies.append(time.perf_counter() - started)
        if response.status != 200:
            errors.append(f"{response.status}: {data[:200]!r}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--clients", type=int, default=50)
    parser.add_argument("--requests", type=int, default=4000, help="in total")
    parser.add_argument("--workers", type=int, default=DEPLOYED_WORKERS)
    parser.add_argument(
        "--threads", type=int, default=1, help="threads per worker (1: sync workers)"
    )
    parser.add_argument("--objects", type=int, default=20)
    parser.add_argument("--rate", type=float, default=2.0, help="paced calls/s per client")
    parser.add_argument("--seconds", type=float, default=20.0, help="length of the paced run")
    parser.add_argument("--database-url")
    args = parser.parse_args()
    env, facts = prepare(
        n_objects=args.objects,
        database_url=args.database_url or fresh_database("givenness_modeling_api_bench"),
    )
    rng = random.Random(0)
    objects = facts["objects"]

    def body() -> bytes:
        return observe_body(facts, rng)

    per_client = max(1, args.requests // args.clients)
    work = [[body() for _ in range(per_client)] for _ in range(args.clients)]
    access_log = str(Path(env["MEDIA_ROOT"]).parent / "access.log")
    with gunicorn(env, workers=args.workers, threads=args.threads, access_log=access_log) as port:
        warm: list[float] = []
        client(port, facts["token"], [body() for _ in range(50)], warm, [])
        latencies: list[float] = []
        errors: list[str] = []
        threads = [
            threading.Thread(target=client, args=(port, facts["token"], w, latencies, errors))
            for w in work
        ]
        started = time.perf_counter()
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        elapsed = time.perf_counter() - started
        time.sleep(0.5)  # let gunicorn write its access log
        paced: dict[str, tuple[list[float], list[float]]] = {}
        for path in (OBSERVE, BARE_READ, BARE):
            n_before = len(server_times(access_log, path))
            round_trips: list[float] = []
            paced_threads = [
                threading.Thread(
                    target=client,
                    args=(
                        port,
                        facts["token"],
                        [body() for _ in range(int(args.rate * args.seconds))],
                        round_trips,
                        errors,
                        args.rate,
                        rng.random() / args.rate,
                        path,
                    ),
                )
                for _ in range(args.clients)
            ]
            for thread in paced_threads:
                thread.start()
            for thread in paced_threads:
                thread.join()
            time.sleep(0.5)
            paced[path] = (
                [1000 * v for v in round_trips],
                server_times(access_log, path)[n_before:],
            )
        single: list[float] = []
        client(port, facts["token"], [body() for _ in range(300)], single, [])
    ms = [1000 * v for v in latencies]
    print(
        f"observe, {len(objects)} objects, {args.clients} concurrent clients, gunicorn "
        f"{args.workers} workers x {args.threads} threads, {len(ms)} requests in {elapsed:.1f} s "
        f"({len(ms) / elapsed:.0f} req/s), errors {len(errors)}"
    )
    print(
        f"  under load: p50 {percentile(ms, 50):.1f} ms, p95 {percentile(ms, 95):.1f} ms, "
        f"p99 {percentile(ms, 99):.1f} ms"
    )
    for path, (round_trips, server) in paced.items():
        print(
            f"  paced, {args.clients} clients x {args.rate:g} calls/s "
            f"({args.clients * args.rate:.0f} req/s offered), {path}: round trip "
            f"p50 {percentile(round_trips, 50):.1f} ms, p95 {percentile(round_trips, 95):.1f} ms, "
            f"p99 {percentile(round_trips, 99):.1f} ms; server time p50 "
            f"{percentile(server, 50):.1f} ms, p95 {percentile(server, 95):.1f} ms"
        )
    one = [1000 * v for v in single]
    print(f"  one client: p50 {percentile(one, 50):.1f} ms, p95 {percentile(one, 95):.1f} ms")
    if errors:
        print("  first error:", errors[0])
        sys.exit(1)


if __name__ == "__main__":
    main()
