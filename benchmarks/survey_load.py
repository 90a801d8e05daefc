"""Load benchmark of the listening survey: complete participant flows against gunicorn + PostgreSQL.

Starts gunicorn on a free port of 127.0.0.1 with a dedicated PostgreSQL database (dropped and
created afresh), imports the demo study, then

1. runs ``--flows`` complete participant flows (entry, consent, memorise, listen with audio
   events, both questions, attention check, demographics, finish), ``--concurrency`` at a time,
   and reports flows per second and p50/p95 latency per step;
2. brings ``--answers`` participants to the questions step and posts their first answer,
   ``--concurrency`` at a time, and compares that throughput with a bare Django JSON view served
   by the same gunicorn (``--answers`` requests as well).

The study's minimum memorise time is set to 0 and the cells' audio durations to 0, so the
server never makes a participant wait; by default every request follows the previous one at
once (saturation), and with ``--think S`` each participant pauses between steps, as a person
reading, listening and clicking would (real pauses are 15 s and more): a pause drawn uniformly
from 0.5 S to 1.5 S, and the first ``--concurrency`` participants arrive spread over ``--arrival``
seconds (default: S), so that the load generator does not march everyone in step. With
``--arrival 0`` they all arrive in the same instant, the worst case of a study going live.

The answer endpoint's throughput is compared with three floors served by the same gunicorn: a
bare JSON view, a view that makes one ORM query, and a view that inserts one row in a
transaction.

    .venv/bin/python benchmarks/survey_load.py [--flows 200] [--answers 1000] [--concurrency 50]
        [--think 1.0] [--arrival S]
"""

import argparse
import http.client
import math
import os
import random
import re
import secrets
import statistics
import sys
import tempfile
import threading
import time
from collections import defaultdict
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from urllib.parse import urlencode, urlsplit

sys.path.insert(0, str(Path(__file__).resolve().parent))

from serving import DEPLOYED_WORKERS, ROOT, gunicorn, percentile, server_env

BENCH_DIR = Path(__file__).resolve().parent

ENTRY_RE = re.compile(r'name="entry" value="([^"]+)"')
CSRF_RE = re.compile(r'name="csrfmiddlewaretoken" value="([^"]+)"')
TARGET_P95_MS = 50.0
TARGET_RATIO = 0.5


class Client:
    """One participant's HTTP/1.1 keep-alive connection with a minimal cookie jar."""

    def __init__(
        self, port: int, timings: dict[str, list[float]], think: float = 0.0, seed: int = 0
    ):
        self.port = port
        self.think = think
        self.random = random.Random(seed)
        self.sent = 0
        self.connection = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
        self.cookies: dict[str, str] = {}
        self.timings = timings

    def request(
        self,
        step: str,
        method: str,
        url: str,
        body: str | bytes | None = None,
        content_type: str = "application/x-www-form-urlencoded",
    ) -> tuple[int, dict, str]:
        headers = {"Host": f"127.0.0.1:{self.port}"}
        if self.cookies:
            headers["Cookie"] = "; ".join(f"{k}={v}" for k, v in self.cookies.items())
        if body is not None:
            headers["Content-Type"] = content_type
            if "csrftoken" in self.cookies:
                headers["X-CSRFToken"] = self.cookies["csrftoken"]
        if self.think and self.sent:
            time.sleep(self.think * self.random.uniform(0.5, 1.5))
        self.sent += 1
        started = time.perf_counter()
        for attempt in range(2):
            try:
                self.connection.request(method, url, body=body, headers=headers)
                response = self.connection.getresponse()
                text = response.read().decode()
                break
            except (http.client.HTTPException, ConnectionError):
                # gunicorn closed an idle keep-alive connection: reconnect once.
                self.connection.close()
                self.connection = http.client.HTTPConnection("127.0.0.1", self.port, timeout=60)
                if attempt:
                    raise
        self.timings[step].append((time.perf_counter() - started) * 1000)
        for header, value in response.getheaders():
            if header.lower() == "set-cookie":
                name, _, rest = value.partition("=")
                self.cookies[name] = rest.split(";", 1)[0]
        return response.status, dict(response.getheaders()), text

    def post_form(self, step: str, url: str, fields: list[tuple[str, str]]):
        return self.request(step, "POST", url, urlencode(fields))


def location(headers: dict) -> str:
    value = headers.get("Location") or headers.get("location") or ""
    return urlsplit(value).path


def run_flow(port: int, slug: str, n: int, timings, think: float = 0.0, delay: float = 0.0) -> None:
    client = Client(port, timings, think, seed=n)
    time.sleep(delay)
    status, _, page = client.request(
        "entry", "GET", f"/s/{slug}/?PROLIFIC_PID=bench{n}&STUDY_ID=s&SESSION_ID=x{n}"
    )
    assert status == 200, (status, page[:300])
    csrf = CSRF_RE.search(page).group(1)
    signed = ENTRY_RE.search(page).group(1)
    status, headers, _ = client.post_form(
        "consent",
        f"/s/{slug}/consent/",
        [("csrfmiddlewaretoken", csrf), ("entry", signed), ("decision", "agree")],
    )
    assert status == 302, status
    url = location(headers)
    base = url.rsplit("/", 2)[0] + "/"
    client.request("memorise page", "GET", url)
    status, headers, _ = client.post_form("memorise", url, [("csrfmiddlewaretoken", csrf)])
    assert status == 302, status
    url = location(headers)
    client.request("listen page", "GET", url)
    events = '{"events": [{"kind": "play", "t": 1, "utterance": 1}, {"kind": "ended", "t": 2000, "utterance": 1, "value": 2.0}]}'
    status, _, _ = client.request("events", "POST", base + "events/", events, "application/json")
    assert status == 200, status
    status, headers, _ = client.post_form("listen", url, [("csrfmiddlewaretoken", csrf)])
    assert status == 302, status
    for _ in range(2):
        url = location(headers)
        client.request("question page", "GET", url)
        objects = [("object", "tube-1")] + ([("object", "box")] if url.endswith("q2/") else [])
        status, headers, _ = client.post_form(
            "answer", url, [("csrfmiddlewaretoken", csrf), *objects]
        )
        assert status == 302, status
    url = location(headers)
    client.request("attention page", "GET", url)
    status, headers, _ = client.post_form(
        "attention", url, [("csrfmiddlewaretoken", csrf), ("choice", "0")]
    )
    assert status == 302, status
    url = location(headers)
    client.request("demographics page", "GET", url)
    status, headers, _ = client.post_form(
        "demographics",
        url,
        [
            ("csrfmiddlewaretoken", csrf),
            ("age", "30"),
            ("gender", "female"),
            ("native_language", "English"),
        ],
    )
    assert status == 302 and "cc=BENCH" in headers.get("Location", ""), (status, headers)
    # Sent on to Prolific with the code; the finish page is what a participant coming back sees.
    finish = url.rsplit("/", 2)[0] + "/finish/"
    status, _, page = client.request("finish page", "GET", finish)
    assert status == 200 and "data-completion-code" in page, status
    client.connection.close()


PAGE_STEPS = {
    "memorise": "memorise",
    "listen": "listen",
    "attention": "attention",
    "about-you": "demographics",
    "finish": "finish",
}


def step_of(method: str, path: str) -> str:
    """Return the benchmark's name of the step a request of the access log belongs to."""
    parts = path.strip("/").split("/")
    if len(parts) == 2:
        return "entry"
    if parts[-1] == "consent":
        return "consent"
    if parts[-1] == "events":
        return "events"
    if parts[-2] == "question":
        return "question page" if method == "GET" else "answer"
    name = PAGE_STEPS[parts[-1]]
    return f"{name} page" if method == "GET" else name


def server_step_times(log: Path, offset: int) -> dict[str, list[float]]:
    """Read gunicorn's own request times (ms) per step from its access log after offset."""
    times: dict[str, list[float]] = defaultdict(list)
    with log.open() as lines:
        lines.seek(offset)
        for line in lines:
            method, path, _, microseconds = line.split()
            times[step_of(method, path)].append(int(microseconds) / 1000)
    return times


def setup_database(database_url: str) -> None:
    """Create the dedicated database, migrate it and import the demo study with bench settings."""
    import psycopg

    name = urlsplit(database_url).path.lstrip("/")
    admin_url = database_url.rsplit("/", 1)[0] + "/postgres"
    with psycopg.connect(admin_url, autocommit=True) as connection:
        connection.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')
        connection.execute(f'CREATE DATABASE "{name}"')
    import django
    from django.core.management import call_command

    django.setup()
    call_command("migrate", verbosity=0)
    from studies.bundles import study_import
    from studies.management.commands.seed_demo import DEMO_BUNDLE
    from survey.models import Cell, SurveySettings
    from survey.services.cells import cells_sync

    study = study_import(directory=DEMO_BUNDLE, status="live")
    # Participants arrive from Prolific, which the study may take only with its completion codes.
    SurveySettings.objects.create(
        study=study,
        memorise_seconds=0,
        target_per_cell=1000,
        prolific_code_valid="BENCHOK",
        prolific_code_excluded="BENCHEX",
        prolific_code_technical="BENCHTP",
    )
    cells_sync(study=study)
    Cell.objects.filter(study=study).update(audio_seconds=0)
    from django.db import connections

    connections.close_all()


def prepare_answerers(slug: str, n: int) -> list[tuple[str, str]]:
    """Bring n participants to their first question in-process; return (question URL, token)."""
    from django.db import connections
    from django.urls import reverse

    from studies.models import Study
    from survey.entry import Entry
    from survey.services.participants import (
        participant_join,
        participant_listened,
        participant_memorised,
    )
    from survey.signatures import token_sign

    study = Study.objects.get(slug=slug)
    urls = []
    for i in range(n):
        participant = participant_join(
            study=study,
            entry=Entry(platform="direct"),
            token=f"answerer-{i}-{secrets.token_hex(6)}",
        )
        participant_memorised(participant=participant)
        participant_listened(participant=participant)
        first = "q1" if participant.question_order == "q1-first" else "q2"
        urls.append(reverse("survey:question", args=[slug, token_sign(participant), first]))
    connections.close_all()
    return urls


def throughput(port: int, concurrency: int, jobs: list, make_request) -> float:
    """Run jobs through make_request(client, job) on concurrency connections; return requests/s."""
    timings: dict[str, list[float]] = defaultdict(list)
    lock = threading.Lock()
    queue = list(jobs)

    def worker() -> None:
        client = Client(port, timings)
        # Each connection gets a CSRF cookie the way a browser would, before the clock starts.
        while True:
            with lock:
                if not queue:
                    break
                job = queue.pop()
            make_request(client, job)
        client.connection.close()

    started = time.perf_counter()
    threads = [threading.Thread(target=worker) for _ in range(concurrency)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return len(jobs) / (time.perf_counter() - started)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--flows", type=int, default=200)
    parser.add_argument("--answers", type=int, default=1000)
    parser.add_argument("--concurrency", type=int, default=50)
    parser.add_argument("--workers", type=int, default=DEPLOYED_WORKERS, help="gunicorn workers")
    parser.add_argument(
        "--threads", type=int, default=1, help="threads per gunicorn worker (1: sync workers)"
    )
    parser.add_argument(
        "--think", type=float, default=0.0, help="mean seconds a participant pauses between steps"
    )
    parser.add_argument(
        "--arrival",
        type=float,
        default=None,
        help="seconds over which the first participants arrive (default: the think time)",
    )
    parser.add_argument(
        "--database-url", default="postgres://postgres@127.0.0.1:5432/givenness_survey_bench"
    )
    args = parser.parse_args()

    env = server_env(args.database_url)
    os.environ.update(
        {
            k: env[k]
            for k in (
                "DATABASE_URL",
                "DJANGO_SETTINGS_MODULE",
                "DEBUG",
                "SECRET_KEY",
                "ALLOWED_HOSTS",
            )
        }
    )
    sys.path[:0] = [str(ROOT), str(BENCH_DIR)]
    print(f"Setting up {args.database_url} ...", flush=True)
    setup_database(args.database_url)
    slug = "ofai-tube"
    answer_urls = prepare_answerers(slug, args.answers)
    access_log = Path(tempfile.mkdtemp()) / "access.log"

    with gunicorn(
        env, workers=args.workers, threads=args.threads, timeout=1800, access_log=access_log
    ) as port:
        print(
            f"gunicorn on 127.0.0.1:{port}: {args.workers} workers x {args.threads} threads; "
            f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f} before the run",
            flush=True,
        )

        # Warm up every worker thread: its database connection and every page's template
        # (one keep-alive connection would only ever reach one worker).
        with ThreadPoolExecutor(max_workers=args.workers * args.threads) as pool:
            for future in [
                pool.submit(run_flow, port, slug, -1 - n, defaultdict(list))
                for n in range(args.workers * args.threads * 2)
            ]:
                future.result()

        time.sleep(0.5)  # let gunicorn flush the warm-up's access log lines
        log_start = access_log.stat().st_size
        arrival = args.think if args.arrival is None else args.arrival
        timings: dict[str, list[float]] = defaultdict(list)
        started = time.perf_counter()
        with ThreadPoolExecutor(max_workers=args.concurrency) as pool:
            for future in [
                pool.submit(
                    run_flow,
                    port,
                    slug,
                    n,
                    timings,
                    args.think,
                    arrival * n / args.concurrency if n < args.concurrency else 0.0,
                )
                for n in range(args.flows)
            ]:
                future.result()
        elapsed = time.perf_counter() - started
        print(
            f"\n{args.flows} complete flows, {args.concurrency} concurrent, "
            f"{args.think:g} s mean think time, the first {args.concurrency} arriving over "
            f"{arrival:g} s: {args.flows / elapsed:.1f} flows/s ({elapsed:.1f} s)"
        )
        time.sleep(0.5)
        server_times = server_step_times(access_log, log_start)
        print(f"{'':<20}{'':>6}{'round trip':>20}{'server time':>20}")
        print(f"{'step':<20}{'n':>6}{'p50 ms':>10}{'p95 ms':>10}{'p50 ms':>10}{'p95 ms':>10}")
        worst = 0.0
        for step, values in timings.items():
            p95 = percentile(values, 95)
            worst = max(worst, p95)
            own = server_times.get(step) or [math.nan]
            print(
                f"{step:<20}{len(values):>6}{statistics.median(values):>10.1f}{p95:>10.1f}"
                f"{statistics.median(own):>10.1f}{percentile(own, 95):>10.1f}"
            )

        def post_answer(client: Client, url: str) -> None:
            if "csrftoken" not in client.cookies:
                client.request("csrf", "GET", f"/s/{slug}/")

            status, _, _ = client.request(
                "answer",
                "POST",
                url,
                urlencode(
                    [("csrfmiddlewaretoken", client.cookies["csrftoken"]), ("object", "tube-1")]
                    + ([("object", "box")] if url.endswith("q2/") else [])
                ),
            )
            assert status == 302, status

        def get_view(path: str):
            def get(client: Client, _job) -> None:
                status, _, _ = client.request(path, "GET", path)
                assert status == 200, status

            return get

        jobs = list(range(args.answers))
        # The bare view runs before and after the answers, so a drift of the machine shows.
        bare_before = throughput(port, args.concurrency, jobs, get_view("/bench/bare/"))
        answers_rps = throughput(port, args.concurrency, answer_urls, post_answer)
        bare_after = throughput(port, args.concurrency, jobs, get_view("/bench/bare/"))
        read_rps = throughput(port, args.concurrency, jobs, get_view("/bench/bare-read/"))
        write_rps = throughput(port, args.concurrency, jobs, get_view("/bench/bare-write/"))
        bare_rps = (bare_before + bare_after) / 2
        ratio = answers_rps / bare_rps
        print(
            f"\nanswer endpoint: {answers_rps:.0f} req/s; bare JSON view: {bare_rps:.0f} req/s "
            f"({bare_before:.0f} before, {bare_after:.0f} after); ratio {ratio:.2f}"
        )
        print(
            f"floors against the bare view: one ORM query {read_rps:.0f} req/s "
            f"(ratio {read_rps / bare_rps:.2f}); one row inserted in a transaction "
            f"{write_rps:.0f} req/s (ratio {write_rps / bare_rps:.2f})"
        )
        print(f"load average after the run: {os.getloadavg()[0]:.1f}")
        ok = worst < TARGET_P95_MS and ratio >= TARGET_RATIO
        print(
            f"targets: p95 < {TARGET_P95_MS:.0f} ms per step ({'met' if worst < TARGET_P95_MS else 'NOT met'}, worst {worst:.1f} ms), "
            f"ratio >= {TARGET_RATIO} ({'met' if ratio >= TARGET_RATIO else 'NOT met'})"
        )
        return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
