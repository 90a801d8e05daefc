"""Server time of the pages people waited for, on the seeded demo, beside a bare view.

Usage: .venv/bin/python benchmarks/pages_bench.py [--requests 50] [--rounds 5]
[--database-url URL]. A fresh database (PostgreSQL if it can be reached, else SQLite) gets
``seed_demo`` (the studies ofai-tube and tea-kitchen, their annotations, crowds, runs and the
demo accounts); the run's report figures are drawn as the worker draws them after a run. This
process then imports the WSGI application as a worker does (DEBUG off, the benchmarks' bare view
mounted) and, logged in with Django's test Client as the researcher and annotator1, times each
page: the home page after log-in, the agreement page, the monologues page (and, beside it, the
page together with the audio its players fetch as it loads), the objects page and the report
download. Requests are interleaved in rounds, so that the machine's drift hits every page alike;
the table gives the first request of each page, the median and p95 of the rest and the SQL
statements of one request.
"""

import argparse
import os
import re
import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from serving import fresh_database, percentile, server_env

PAGES = {
    "home after log-in": ("researcher", "/"),
    "home, annotator": ("annotator1", "/"),
    "agreement": ("researcher", "/annotate/ofai-tube/agreement/"),
    "monologues": ("researcher", "/studies/ofai-tube/monologues/"),
    "objects": ("researcher", "/studies/ofai-tube/objects/"),
    "report.html": ("researcher", "/modeling/ofai-tube/runs/{run}/report.html"),
    "bare view": ("researcher", "/bench/bare/"),
}
# A player with any other preload fetches (part of) its file as the page loads.
LOADED_AUDIO = re.compile(r'<audio[^>]*preload="(?!none")[^"]*"[^>]*>\s*<source src="([^"]+)"')


def prepare(database_url: str) -> float:
    """Point Django at a fresh database, seed the demo, draw its runs' figures; return ms a run."""
    os.environ.update(server_env(database_url))
    sys.path[:0] = os.environ["PYTHONPATH"].split(os.pathsep)
    import django

    django.setup()
    from django.core.cache import cache
    from django.core.management import call_command
    from django.test.utils import override_settings

    from modeling.models import ModelRun
    from modeling.reports import figure_files

    call_command("migrate", verbosity=0)
    with override_settings(DEBUG=True):  # the demo accounts exist only on a DEBUG installation
        call_command("seed_demo", stdout=open(os.devnull, "w"))  # noqa: SIM115
    cache.clear()  # the benchmark's own database: figures of an earlier run are drawn again
    runs = list(ModelRun.objects.filter(status=ModelRun.Status.FINISHED))
    started = time.perf_counter()
    for run in runs:
        figure_files.figures_draw(run)
    return 1000 * (time.perf_counter() - started) / len(runs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--requests", type=int, default=50, help="per page")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--database-url")
    args = parser.parse_args()
    drawing = prepare(args.database_url or fresh_database("givenness_pages_bench"))
    # Static files are served from the apps' folders here (bench_settings), not collected.
    warnings.filterwarnings("ignore", message="No directory at")
    from django.db import connection
    from django.test import Client
    from django.test.utils import CaptureQueriesContext

    # A worker's start: the views imported, the routes' index and the templates built.
    import config.wsgi  # noqa: F401
    from modeling.models import ModelRun
    from studies.demo_accounts import DEMO_ACCOUNTS

    run = ModelRun.objects.filter(study__slug="ofai-tube").order_by("pk").first()
    passwords = {username: password for username, password, _ in DEMO_ACCOUNTS}
    clients = {}
    for username in {user for user, _ in PAGES.values()}:
        clients[username] = Client(HTTP_HOST="127.0.0.1")
        form = {"username": username, "password": passwords[username]}  # the log-in form's POST
        assert clients[username].post("/accounts/login/", form).status_code == 302

    def get(name: str) -> tuple[float, int, bytes]:
        user, path = PAGES[name]
        with CaptureQueriesContext(connection) as queries:
            started = time.perf_counter()
            response = clients[user].get(path.format(run=run.pk))
            content = b"".join(response) if response.streaming else response.content
            elapsed = 1000 * (time.perf_counter() - started)
        if response.status_code != 200:
            sys.exit(f"{name} {path}: {response.status_code}")
        return elapsed, len(queries), content

    def monologues_loaded() -> tuple[float, int, bytes]:
        elapsed, queries, page = get("monologues")
        for source in LOADED_AUDIO.findall(page.decode()):
            started = time.perf_counter()
            response = clients["researcher"].get(source)
            b"".join(response) if response.streaming else response.content
            response.close()
            elapsed += 1000 * (time.perf_counter() - started)
        return elapsed, queries, page

    cases = {name: (lambda name=name: get(name)) for name in PAGES}
    cases["monologues + audio it loads"] = monologues_loaded
    first = {name: case()[0] for name, case in cases.items()}
    times: dict[str, list[float]] = {name: [] for name in cases}
    counts: dict[str, int] = {}
    for _ in range(args.rounds):
        for name, case in cases.items():
            for _ in range(max(1, args.requests // args.rounds)):
                elapsed, counts[name], _ = case()
                times[name].append(elapsed)
    audio = len(LOADED_AUDIO.findall(get("monologues")[2].decode()))
    print(
        f"{connection.vendor}, {os.cpu_count()} CPUs, load average "
        f"{' '.join(f'{x:.1f}' for x in os.getloadavg())}; {len(times['bare view'])} requests a "
        f"page after its first; the monologues page's players load {audio} audio files; the "
        f"worker drew a run's report figures in {drawing:.0f} ms"
    )
    print("| page | first ms | median ms | p95 ms | SQL statements |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for name, ms in times.items():
        print(
            f"| {name} | {first[name]:.1f} | {percentile(ms, 50):.1f} | {percentile(ms, 95):.1f} "
            f"| {counts[name]} |"
        )


if __name__ == "__main__":
    main()
