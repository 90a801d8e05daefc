"""Time POST /api/engine/observe in-process: no server, no network, no other client.

Usage: .venv/bin/python benchmarks/modeling_inprocess.py [--calls 600] [--pause-ms 20]
[--database-url URL]. A fresh database (PostgreSQL if it can be reached) gets the same
simulated 20-object study and run as benchmarks/modeling_api.py; this process then calls the
project's WSGI application directly, interleaving observe with the two floors of that
benchmark (a bare view, a view making one ORM query), first back to back, then with a pause
before every call, as a robot at its pace leaves the server idle between calls. What the call
costs here is what the application costs; what gunicorn adds on top is the rest.
"""

import argparse
import io
import os
import random
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from modeling_server import observe_body, prepare
from serving import fresh_database, percentile

CASES = {
    "observe": ("POST", "/api/engine/observe"),
    "one query": ("GET", "/bench/bare-read/"),
    "bare": ("GET", "/bench/bare/"),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--calls", type=int, default=600, help="per case and mode")
    parser.add_argument("--pause-ms", type=float, default=20.0, help="before each paced call")
    parser.add_argument("--database-url")
    args = parser.parse_args()
    env, facts = prepare(
        n_objects=20,
        database_url=args.database_url or fresh_database("givenness_modeling_inprocess_bench"),
    )
    os.environ.update(env)
    sys.path[:0] = env["PYTHONPATH"].split(":")
    from config.wsgi import application

    rng = random.Random(0)

    def call(method: str, path: str) -> float:
        data = observe_body(facts, rng) if method == "POST" else b""
        environ = {
            "REQUEST_METHOD": method,
            "PATH_INFO": path,
            "SERVER_NAME": "127.0.0.1",
            "SERVER_PORT": "8000",
            "HTTP_HOST": "127.0.0.1",
            "wsgi.url_scheme": "http",
            "wsgi.input": io.BytesIO(data),
            "CONTENT_LENGTH": str(len(data)),
            "CONTENT_TYPE": "application/json",
            "HTTP_AUTHORIZATION": f"Token {facts['token']}",
        }
        statuses = []
        started = time.perf_counter()
        response = application(environ, lambda status, headers: statuses.append(status))
        b"".join(response)
        response.close()  # request_finished, as a server sends it
        elapsed = time.perf_counter() - started
        if not statuses[0].startswith("200"):
            sys.exit(f"{method} {path}: {statuses[0]}")
        return 1000 * elapsed

    for method, path in CASES.values():  # warm every code path first
        for _ in range(100):
            call(method, path)
    for mode, pause in (("back to back", 0.0), (f"{args.pause_ms:g} ms pause", args.pause_ms)):
        times: dict[str, list[float]] = {name: [] for name in CASES}
        for _ in range(10):  # interleaved rounds, so that drift hits every case alike
            for name, (method, path) in CASES.items():
                for _ in range(args.calls // 10):
                    if pause:
                        time.sleep(pause / 1000)
                    times[name].append(call(method, path))
        print(f"in-process, {mode}, {args.calls} calls each:")
        for name, ms in times.items():
            print(f"  {name:10s} p50 {percentile(ms, 50):.2f} ms, p95 {percentile(ms, 95):.2f} ms")


if __name__ == "__main__":
    main()
