"""Cost of the project's cache against Django's database cache and the cache it replaced.

Usage: .venv/bin/python benchmarks/cache_bench.py [--operations 3000] [--rounds 5]
[--database-url URL]. A fresh database (PostgreSQL if it can be reached, else SQLite) is
migrated; then each backend does what a throttle does at every API call, a read of the
client's history and a write of it with a new entry (a list of up to 60 floats, 60 s), over a
few hundred clients. The three backends are timed in interleaved rounds, so that the machine's
drift hits them alike: the project's `core.cache.ModelCache` (the ORM's public API, one
INSERT ... ON CONFLICT per write), Django's own `DatabaseCache` (the naive way: it counts the
table, reads the key and updates or inserts in a transaction at every write) and the backend
the project used before, which overrode `DatabaseCache.set` with its private attributes
(rebuilt here only to be measured). The table gives the median time of a read plus a write and
the statements of one.
"""

import argparse
import base64
import os
import pickle
import random
import statistics
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from serving import fresh_database, server_env


def _previous_backend():
    """Return the cache class the project used before ModelCache, as it was."""
    from django.core.cache.backends.base import DEFAULT_TIMEOUT
    from django.core.cache.backends.db import DatabaseCache
    from django.db import connections, router

    class UpsertDatabaseCache(DatabaseCache):
        def set(self, key, value, timeout=DEFAULT_TIMEOUT, version=None):
            key = self.make_and_validate_key(key, version=version)
            timeout = self.get_backend_timeout(timeout)
            connection = connections[router.db_for_write(self.cache_model_class)]
            quote = connection.ops.quote_name
            table = quote(self._table)
            expires = datetime.max if timeout is None else datetime.fromtimestamp(timeout, tz=UTC)
            expires = connection.ops.adapt_datetimefield_value(expires.replace(microsecond=0))
            pickled = base64.b64encode(pickle.dumps(value, self.pickle_protocol)).decode("latin1")
            with connection.cursor() as cursor:
                cursor.execute(
                    f"INSERT INTO {table} (cache_key, value, expires) VALUES (%s, %s, %s) "
                    "ON CONFLICT (cache_key) DO UPDATE "
                    "SET value = EXCLUDED.value, expires = EXCLUDED.expires",
                    [key, pickled, expires],
                )

    return UpsertDatabaseCache


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--operations", type=int, default=3000)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--database-url", default=None)
    args = parser.parse_args()
    database_url = args.database_url or fresh_database("givenness_bench_cache")
    os.environ.update(server_env(database_url))
    sys.path[:0] = os.environ["PYTHONPATH"].split(os.pathsep)
    import django

    django.setup()
    from django.core.cache.backends.db import DatabaseCache
    from django.core.management import call_command
    from django.db import connection
    from django.test.utils import CaptureQueriesContext

    from core import cache as project_cache

    call_command("migrate", verbosity=0)
    call_command("createcachetable", "bench_django_cache", verbosity=0)
    backends = {
        "ModelCache (the project's)": project_cache.ModelCache(
            "", {"OPTIONS": {"MAX_ENTRIES": 10_000}}
        ),
        "DatabaseCache (Django's)": DatabaseCache(
            "bench_django_cache", {"OPTIONS": {"MAX_ENTRIES": 10_000}}
        ),
    }
    if connection.vendor == "postgresql":
        backends["previous (private attributes)"] = _previous_backend()(
            "bench_django_cache", {"OPTIONS": {"MAX_ENTRIES": 10_000}}
        )
    clients = [f"throttle_api_{k}" for k in range(300)]
    rng = random.Random(0)

    def throttle_call(backend, key: str) -> None:
        history = backend.get(key, [])
        backend.set(key, [time.time(), *history][:60], 60)

    times: dict[str, list[float]] = {name: [] for name in backends}
    for _ in range(args.rounds):
        for name, backend in backends.items():
            keys = [rng.choice(clients) for _ in range(args.operations)]
            start = time.perf_counter()
            for key in keys:
                throttle_call(backend, key)
            times[name].append((time.perf_counter() - start) / args.operations)
    print(f"database: {connection.vendor}; {args.rounds} rounds x {args.operations} calls")
    print(f"{'backend':<34}{'read + write, median':>22}{'statements':>12}")
    for name, backend in backends.items():
        with CaptureQueriesContext(connection) as queries:
            throttle_call(backend, clients[0])
        median = statistics.median(times[name]) * 1e6
        print(f"{name:<34}{median:>19.0f} µs{len(queries.captured_queries):>12}")


if __name__ == "__main__":
    main()
