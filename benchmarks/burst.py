"""A Prolific launch: N participants arrive within a minute and each takes the whole survey.

For every size of ``--sizes`` (default 1,000, 2,000, 3,000 and 5,000): a fresh PostgreSQL
database with the demo study (benchmarks/survey_load.py's set-up), gunicorn started with
gunicorn.conf.py alone (the recommended configuration: no worker option is passed unless
``--workers`` is given), one untimed flow per worker, then

1. the app: N participants arrive at random instants within ``--window`` seconds (60) and each
   takes a complete flow of 16 requests (entry, consent, memorise, listen with its audio
   events, both questions, attention check, demographics, finish), pausing 5-20 s (uniformly,
   ``--pause``) before every request after the first, as a person reading and clicking does;
2. the floor: the same arrivals and pauses against a bare Django view (a constant JSON answer)
   served by the same gunicorn, 16 requests per participant.

Each request is a new connection, as gunicorn's sync workers close every connection after one
answer. Reported per phase: round trip p50/p95/p99/max, gunicorn's own time per request (its
access log), connection errors (refused, reset, closed without an answer, 60 s timeouts: the
participant stops there), completed flows, requests per second at the peak, the app's CPU per
request (the gunicorn workers' user + system time over the requests they answered) and the load
average. Before the server starts, one flow is run in this process with Django's test client,
its SQL statements counted per step. The load generator is one asyncio loop, on the same CPUs.

    .venv/bin/python benchmarks/burst.py [--sizes 1000,2000,3000,5000] [--window 60]
        [--pause 5 20] [--workers N --threads T] [--no-bare]
"""

import argparse
import asyncio
import os
import random
import re
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import urlencode, urlsplit

sys.path.insert(0, str(Path(__file__).resolve().parent))

from serving import ROOT, free_port, gunicorn_start, gunicorn_stop, percentile, server_env
from survey_load import CSRF_RE, ENTRY_RE, setup_database

SLUG = "ofai-tube"
TIMEOUT = 60.0
TARGET_P95_MS = 50.0
EVENTS = (
    '{"events": [{"kind": "play", "t": 1, "utterance": 1}, '
    '{"kind": "ended", "t": 2000, "utterance": 1, "value": 2.0}]}'
)
STATUS_RE = re.compile(rb"HTTP/1\.[01] (\d{3})")


class Failed(Exception):
    """A request got no answer: the participant gives up there."""


@dataclass
class Phase:
    """What one phase measured: round trips, errors and completed flows."""

    times: list[float] = field(default_factory=list)
    sent_at: list[float] = field(default_factory=list)
    errors: Counter = field(default_factory=Counter)
    statuses: Counter = field(default_factory=Counter)
    completed: int = 0
    stopped: int = 0
    unexpected: list[str] = field(default_factory=list)


class Participant:
    """One participant's browser: a cookie jar, a new connection per request."""

    def __init__(self, port: int, phase: Phase, rng: random.Random, pause: tuple[float, float]):
        self.port, self.phase, self.rng, self.pause = port, phase, rng, pause
        self.cookies: dict[str, str] = {}
        self.sent = 0

    async def request(
        self, method: str, url: str, body: str | None = None, kind: str = "form"
    ) -> tuple[int, dict[str, str], str]:
        if self.sent:
            await asyncio.sleep(self.rng.uniform(*self.pause))
        self.sent += 1
        lines = [f"{method} {url} HTTP/1.1", f"Host: 127.0.0.1:{self.port}", "Connection: close"]
        if self.cookies:
            lines.append("Cookie: " + "; ".join(f"{k}={v}" for k, v in self.cookies.items()))
        payload = (body or "").encode()
        if body is not None:
            content_type = (
                "application/json" if kind == "json" else "application/x-www-form-urlencoded"
            )
            lines += [f"Content-Type: {content_type}", f"Content-Length: {len(payload)}"]
            if "csrftoken" in self.cookies:
                lines.append(f"X-CSRFToken: {self.cookies['csrftoken']}")
        raw = ("\r\n".join(lines) + "\r\n\r\n").encode() + payload
        started = time.perf_counter()
        try:
            reader, writer = await asyncio.wait_for(
                asyncio.open_connection("127.0.0.1", self.port), TIMEOUT
            )
            try:
                writer.write(raw)
                answer = await asyncio.wait_for(reader.read(-1), TIMEOUT)
            finally:
                writer.close()
        except TimeoutError as error:
            self.phase.errors["timeout"] += 1
            raise Failed from error
        except OSError as error:
            self.phase.errors[type(error).__name__] += 1
            raise Failed from error
        head, _, text = answer.partition(b"\r\n\r\n")
        status = STATUS_RE.match(head)
        if status is None:
            self.phase.errors["closed without an answer"] += 1
            raise Failed
        self.phase.times.append((time.perf_counter() - started) * 1000)
        self.phase.sent_at.append(started)
        headers: dict[str, str] = {}
        for line in head.decode("latin-1").split("\r\n")[1:]:
            name, _, value = line.partition(":")
            name, value = name.strip().lower(), value.strip()
            if name == "set-cookie":
                key, _, rest = value.partition("=")
                self.cookies[key] = rest.split(";", 1)[0]
            headers[name] = value
        self.phase.statuses[int(status.group(1))] += 1
        return int(status.group(1)), headers, text.decode("utf-8", "replace")

    async def post(self, url: str, fields: list[tuple[str, str]]):
        return await self.request("POST", url, urlencode(fields))


def _expect(condition: bool, what: str) -> None:
    if not condition:
        raise AssertionError(what)


async def survey_flow(person: Participant, n: int) -> None:
    """Take the survey as a participant from Prolific does, page by page."""
    query = f"?PROLIFIC_PID=burst{n}&STUDY_ID=s&SESSION_ID=x{n}"
    status, _, page = await person.request("GET", f"/s/{SLUG}/{query}")
    _expect(status == 200, f"entry {status}")
    csrf = CSRF_RE.search(page).group(1)
    token = [("csrfmiddlewaretoken", csrf)]
    signed = ENTRY_RE.search(page).group(1)
    status, headers, _ = await person.post(
        f"/s/{SLUG}/consent/", [*token, ("entry", signed), ("decision", "agree")]
    )
    _expect(status == 302, f"consent {status}")
    url = urlsplit(headers["location"]).path
    base = url.rsplit("/", 2)[0] + "/"
    for _ in ("memorise", "listen"):
        status, _, _ = await person.request("GET", url)
        _expect(status == 200, f"{url} {status}")
        if url.endswith("listen/"):
            status, _, _ = await person.request("POST", base + "events/", EVENTS, "json")
            _expect(status == 200, f"events {status}")
        status, headers, _ = await person.post(url, token)
        _expect(status == 302, f"{url} POST {status}")
        url = urlsplit(headers["location"]).path
    for _ in range(2):
        status, _, _ = await person.request("GET", url)
        _expect(status == 200, f"{url} {status}")
        objects = [("object", "tube-1")] + ([("object", "box")] if url.endswith("q2/") else [])
        status, headers, _ = await person.post(url, [*token, *objects])
        _expect(status == 302, f"{url} POST {status}")
        url = urlsplit(headers["location"]).path
    status, _, _ = await person.request("GET", url)
    _expect(status == 200, f"{url} {status}")
    status, headers, _ = await person.post(url, [*token, ("choice", "0")])
    _expect(status == 302, f"attention {status}")
    url = urlsplit(headers["location"]).path
    status, _, _ = await person.request("GET", url)
    _expect(status == 200, f"{url} {status}")
    about = [("age", "30"), ("gender", "female"), ("native_language", "English")]
    status, headers, _ = await person.post(url, [*token, *about])
    _expect(status == 302 and "cc=BENCH" in headers.get("location", ""), f"about you {status}")
    status, _, page = await person.request("GET", base + "finish/")
    _expect(status == 200 and "data-completion-code" in page, f"finish {status}")


async def bare_flow(person: Participant, n: int) -> None:
    """Make the flow's 16 requests, at the same pace, to the bare view."""
    for _ in range(16):
        status, _, _ = await person.request("GET", "/bench/bare/")
        _expect(status == 200, f"bare {status}")


async def burst(
    port: int, flow, size: int, window: float, pause, seed: int, limit: float = 3600
) -> Phase:
    """Let size participants arrive at random within window seconds, each taking flow.

    A flow still running limit seconds after the first arrival is stopped, and not complete.
    """
    phase = Phase()
    rng = random.Random(seed)
    arrivals = sorted(rng.uniform(0, window) for _ in range(size))

    async def one(n: int, at: float) -> None:
        await asyncio.sleep(at)
        person = Participant(port, phase, random.Random(seed * 100_003 + n), pause)
        try:
            await flow(person, n)
            phase.completed += 1
        except Failed:
            pass
        except (AssertionError, AttributeError, KeyError) as error:
            phase.unexpected.append(f"{type(error).__name__}: {error}")

    tasks = [asyncio.create_task(one(seed * 1_000_000 + n, at)) for n, at in enumerate(arrivals)]
    _, late = await asyncio.wait(tasks, timeout=limit)
    for task in late:
        task.cancel()
    phase.stopped = len(late)
    return phase


def worker_cpu(master: int) -> float:
    """Return the user + system CPU seconds of gunicorn's workers so far."""
    ticks = os.sysconf("SC_CLK_TCK")
    try:
        children = Path(f"/proc/{master}/task/{master}/children").read_text().split()
    except OSError:
        return 0.0
    total = 0
    for child in children:
        try:
            fields = Path(f"/proc/{child}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        total += int(fields[11]) + int(fields[12])  # utime, stime
    return total / ticks


def listen_overflows() -> int:
    """Return the kernel's count of connections dropped because an accept queue was full."""
    lines = [line.split() for line in Path("/proc/net/netstat").read_text().splitlines()]
    for names, values in zip(lines[::2], lines[1::2], strict=False):
        if names[0] == "TcpExt:":
            return int(values[names.index("ListenDrops")])
    return 0


class QueueWatch:
    """Sample the listening socket's accept queue (ss's Recv-Q) every 0.2 s in a thread."""

    def __init__(self, port: int):
        self.port, self.deepest, self.backlog = port, 0, 0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.watch, daemon=True)

    def watch(self) -> None:
        while not self.stop.wait(0.2):
            out = subprocess.run(
                ["ss", "-ltnH", f"sport = :{self.port}"], capture_output=True, text=True
            ).stdout.split()
            if len(out) >= 3:
                self.deepest = max(self.deepest, int(out[1]))
                self.backlog = int(out[2])

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *_):
        self.stop.set()
        self.thread.join()


def logged_times(log: Path, start: int) -> list[float]:
    """Return gunicorn's own time (ms) of every request in its access log after start bytes."""
    with log.open("rb") as lines:
        lines.seek(start)
        return [int(line.split()[3]) / 1000 for line in lines if len(line.split()) == 4]


def flow_statements(worker: str) -> tuple[int, dict[str, int]]:
    """Run one participant's flow in this process and count its SQL statements per step."""
    from django.db import connection
    from django.test import Client
    from django.test.utils import CaptureQueriesContext

    client = Client(enforce_csrf_checks=True, HTTP_HOST="127.0.0.1")
    counts: dict[str, int] = defaultdict(int)

    def send(step: str, method: str, url: str, data: str | None = None, json: bool = False):
        with CaptureQueriesContext(connection) as queries:
            if method == "GET":
                response = client.get(url)
            else:
                response = client.post(
                    url,
                    data,
                    content_type="application/json"
                    if json
                    else "application/x-www-form-urlencoded",
                    HTTP_X_CSRFTOKEN=client.cookies["csrftoken"].value,
                )
        counts[step] += len(queries)
        return response

    page = send("entry", "GET", f"/s/{SLUG}/?PROLIFIC_PID={worker}&STUDY_ID=s&SESSION_ID=c")
    text = page.content.decode()
    token = [("csrfmiddlewaretoken", CSRF_RE.search(text).group(1))]
    signed = ENTRY_RE.search(text).group(1)
    fields = [*token, ("entry", signed), ("decision", "agree")]
    response = send("consent", "POST", f"/s/{SLUG}/consent/", urlencode(fields))
    url = urlsplit(response["Location"]).path
    base = url.rsplit("/", 2)[0] + "/"
    for step in ("memorise", "listen"):
        send(f"{step} page", "GET", url)
        if step == "listen":
            send("events", "POST", base + "events/", EVENTS, json=True)
        url = urlsplit(send(step, "POST", url, urlencode(token))["Location"]).path
    for _ in range(2):
        send("question page", "GET", url)
        objects = [("object", "tube-1")] + ([("object", "box")] if url.endswith("q2/") else [])
        url = urlsplit(send("answer", "POST", url, urlencode([*token, *objects]))["Location"]).path
    send("attention page", "GET", url)
    url = urlsplit(send("attention", "POST", url, urlencode([*token, ("choice", "0")]))["Location"])
    url = url.path
    send("demographics page", "GET", url)
    about = [("age", "30"), ("gender", "female"), ("native_language", "English")]
    response = send("demographics", "POST", url, urlencode([*token, *about]))
    assert "cc=BENCH" in response["Location"], response["Location"]
    send("finish page", "GET", base + "finish/")
    return sum(counts.values()), dict(counts)


def report(
    name: str, phase: Phase, server: list[float], cpu: float, size: int, queue: QueueWatch
) -> dict:
    """Print one phase's line and return its figures."""
    times = phase.times or [float("nan")]
    requests = len(phase.times)
    per_second = Counter(int(t) for t in phase.sent_at)
    peak = max(per_second.values()) if per_second else 0
    errors = sum(phase.errors.values())
    figures = {
        "p50": percentile(times, 50),
        "p95": percentile(times, 95),
        "p99": percentile(times, 99),
        "max": max(times),
        "server_p95": percentile(server, 95) if server else float("nan"),
        "errors": errors,
        "completed": phase.completed,
        "cpu_ms": cpu * 1000 / max(1, len(server)),
    }
    print(
        f"  {name:<5} {requests:>6} requests, peak {peak} req/s; round trip p50 "
        f"{figures['p50']:.1f}, p95 {figures['p95']:.1f}, p99 {figures['p99']:.1f}, max "
        f"{figures['max']:.0f} ms; server p95 {figures['server_p95']:.1f} ms; "
        f"{figures['cpu_ms']:.2f} ms app CPU per request; {errors} connection errors "
        f"{dict(phase.errors) or ''}; {phase.completed} of {size} flows complete "
        f"({phase.stopped} stopped at the time limit); accept "
        f"queue at most {queue.deepest} of {queue.backlog}",
        flush=True,
    )
    if phase.unexpected:
        print(f"  unexpected answers: {Counter(phase.unexpected).most_common(5)}")
    return figures


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", default="1000,2000,3000,5000")
    parser.add_argument("--window", type=float, default=60.0, help="seconds of arrivals")
    parser.add_argument(
        "--pause", type=float, nargs=2, default=(5.0, 20.0), help="seconds between steps"
    )
    parser.add_argument(
        "--workers", type=int, default=None, help="override gunicorn.conf.py's workers"
    )
    parser.add_argument("--threads", type=int, default=1, help="with --workers: threads each")
    parser.add_argument(
        "--bare-sizes",
        default=None,
        help="sizes that also get the bare view's burst (default: all)",
    )
    parser.add_argument(
        "--limit", type=float, default=480, help="seconds after which a phase's flows are stopped"
    )
    parser.add_argument(
        "--database-url", default="postgres://postgres@127.0.0.1:5432/givenness_burst_bench"
    )
    args = parser.parse_args()
    env = server_env(args.database_url)
    os.environ.update(env)
    sys.path[:0] = [str(ROOT), str(ROOT / "benchmarks")]
    held = 0
    for index, size in enumerate(int(s) for s in args.sizes.split(",")):
        print(
            f"\n{size} arrivals in {args.window:g} s; setting up a fresh database ...", flush=True
        )
        setup_database(args.database_url)
        # The first consent numbers the consent text's wording; every later one finds it.
        flow_statements("first")
        total, per_step = flow_statements("counted")
        print(f"  SQL statements per flow: {total} ({per_step})")
        from django.db import connections

        connections.close_all()
        log = Path(tempfile.mkdtemp()) / "access.log"
        port = free_port()
        process = gunicorn_start(
            env, port=port, workers=args.workers, threads=args.threads, access_log=log
        )
        try:
            asyncio.run(burst(port, survey_flow, 4, 0.0, (0.0, 0.0), 999 + index))  # warm-up
            time.sleep(0.5)
            results = {}
            bare_sizes = args.sizes if args.bare_sizes is None else args.bare_sizes
            with_bare = str(size) in bare_sizes.split(",")
            phases = [("app", survey_flow)] + ([("bare", bare_flow)] if with_bare else [])
            for name, flow in phases:
                start = log.stat().st_size
                cpu = worker_cpu(process.pid)
                load, drops = os.getloadavg()[0], listen_overflows()
                with QueueWatch(port) as queue:
                    phase = asyncio.run(
                        burst(port, flow, size, args.window, args.pause, index + 1, args.limit)
                    )
                used = worker_cpu(process.pid) - cpu
                time.sleep(0.5)
                print(
                    f"  load average {load:.1f} at the start, {os.getloadavg()[0]:.1f} at the "
                    f"end; connections dropped by the kernel (any port): "
                    f"{listen_overflows() - drops}"
                )
                results[name] = report(name, phase, logged_times(log, start), used, size, queue)
        finally:
            gunicorn_stop(process)
        app = results["app"]
        if app["p95"] < TARGET_P95_MS and app["errors"] == 0 and app["completed"] == size:
            held = size
    print(
        f"\nheld (p95 < {TARGET_P95_MS:.0f} ms, no connection error, every flow complete): {held}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
