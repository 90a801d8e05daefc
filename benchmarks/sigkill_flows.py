"""Crash test: participant flows and annotators while gunicorn is killed with SIGKILL and restarted.

Starts gunicorn (DEBUG off, the deployment's worker count) on a free port of 127.0.0.1 over a
fresh PostgreSQL database with the demo study (benchmarks/survey_load.py's set-up), then runs
``--flows`` complete participant flows (``--concurrency`` at a time, ``--think`` seconds between
steps) and ``--annotators`` annotators creating ``--mentions`` mentions each through the API,
while a killer sends SIGKILL ``--kills`` times, ``--interval`` seconds apart: alternately to one
worker (the master starts another) and to the master with all its workers (then gunicorn is
started again on the same port, as a supervisor would).

Clients retry a request that got no answer (connection refused or reset) up to ``--retries``
times, 0.25 s apart; a step the server already took is answered with an error page, after which
the participant asks for its current step again, as a browser's reload would. Afterwards the
database is compared with what the clients were told:

- every answer acknowledged (a redirect after the POST) is stored exactly once, with the chosen
  objects; every flow acknowledged as finished is a completed participant;
- every mention acknowledged (201 with its id) is stored exactly once, and no span of one
  annotator is stored twice (a retried create whose first attempt went through).

Exits 1 if anything was lost or duplicated. Loopback only; bounded in requests and time.

    .venv/bin/python benchmarks/sigkill_flows.py [--flows 60] [--annotators 3] [--kills 6]
"""

import argparse
import contextlib
import http.client
import json
import os
import signal
import sys
import tempfile
import threading
import time
from collections import Counter, defaultdict
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from urllib.parse import urlencode, urlsplit

sys.path.insert(0, str(Path(__file__).resolve().parent))

from serving import (
    DEPLOYED_WORKERS,
    ROOT,
    annotators_at_work,
    free_port,
    gunicorn_start,
    gunicorn_stop,
    server_env,
)
from survey_load import CSRF_RE, ENTRY_RE, location, setup_database

SLUG = "ofai-tube"
NO_ANSWER = (ConnectionError, http.client.HTTPException, TimeoutError, OSError)


class Unreachable(Exception):
    """The server gave no answer to a request after every retry."""


class Browser:
    """A participant's or annotator's connection: cookies, and retries when no answer comes."""

    def __init__(self, port: int, retries: int, log: Counter):
        self.port = port
        self.retries = retries
        self.log = log
        self.cookies: dict[str, str] = {}
        self.headers: dict[str, str] = {}

    def request(self, method: str, url: str, body: str | None = None, kind: str = "form"):
        """Send one request, again after a missing answer; return (status, headers, text, tries)."""
        headers = {"Host": f"127.0.0.1:{self.port}", **self.headers}
        if self.cookies:
            headers["Cookie"] = "; ".join(f"{k}={v}" for k, v in self.cookies.items())
        if body is not None:
            headers["Content-Type"] = (
                "application/json" if kind == "json" else "application/x-www-form-urlencoded"
            )
            if "csrftoken" in self.cookies:
                headers["X-CSRFToken"] = self.cookies["csrftoken"]
        for attempt in range(self.retries + 1):
            connection = http.client.HTTPConnection("127.0.0.1", self.port, timeout=30)
            try:
                connection.request(method, url, body=body, headers=headers)
                response = connection.getresponse()
                text = response.read().decode()
            except ConnectionRefusedError:
                self.log["refused (no server), retried"] += 1
                time.sleep(0.25)
                continue
            except NO_ANSWER:
                # Cut after the request was sent: a worker killed while answering it, or the
                # master killed with the connection still waiting in its queue.
                self.log[f"cut after sending ({method}), retried"] += 1
                time.sleep(0.25)
                continue
            finally:
                connection.close()
            if response.status >= 500:
                self.log[f"{response.status} {method} {url.split('/')[-2] or url}"] += 1
            for header, value in response.getheaders():
                if header.lower() == "set-cookie":
                    name, _, rest = value.partition("=")
                    self.cookies[name] = rest.split(";", 1)[0]
            return response.status, dict(response.getheaders()), text, attempt + 1
        raise Unreachable(f"{method} {url}")


def participant_flow(port: int, n: int, think: float, retries: int, acks: dict, log: Counter):
    """Walk one participant through the survey, recording what the server acknowledged."""
    browser = Browser(port, retries, log)
    status, _, page, _ = browser.request("GET", f"/s/{SLUG}/?PROLIFIC_PID=crash{n}")
    csrf, signed = CSRF_RE.search(page).group(1), ENTRY_RE.search(page).group(1)
    status, headers, _, _ = browser.request(
        "POST",
        f"/s/{SLUG}/consent/",
        urlencode([("csrfmiddlewaretoken", csrf), ("entry", signed), ("decision", "agree")]),
    )
    if status != 302:  # a retried consent: the cookie of the first attempt leads on
        status, headers, _, _ = browser.request("GET", f"/s/{SLUG}/")
    url = location(headers)
    for _ in range(20):  # more than the steps of a flow: a bound, not a count
        time.sleep(think)
        if url.endswith("/finish/"):
            status, _, page, _ = browser.request("GET", url)
            if status == 200 and "data-completion-code" in page:
                acks["finished"].add(f"crash{n}")
            return
        step = url.rstrip("/").split("/")[-1]
        fields = [("csrfmiddlewaretoken", csrf)]
        chosen: list[str] = []
        if url.endswith("/q1/"):
            chosen = ["tube-1"]
        elif url.endswith("/q2/"):
            chosen = ["tube-1", "box"]
        fields += [("object", o) for o in chosen]
        if step == "attention":
            fields.append(("choice", "0"))
        elif step == "about-you":
            fields += [("age", "30"), ("gender", "female"), ("native_language", "English")]
        elif step == "listen":
            browser.request(
                "POST",
                url.rsplit("/", 2)[0] + "/events/",
                json.dumps({"events": [{"kind": "ended", "t": 1, "utterance": 1, "value": 1.0}]}),
                kind="json",
            )
        status, headers, _, _ = browser.request("POST", url, urlencode(fields))
        if status == 302:
            if chosen:
                acks["answers"].append((f"crash{n}", step, tuple(sorted(chosen))))
            if urlsplit(headers.get("Location") or "").netloc:
                acks["finished"].add(f"crash{n}")  # sent to another site: Prolific, with the code
                return
            url = location(headers)
        else:  # the step was taken by an attempt whose answer was lost: ask where we are
            status, headers, _, _ = browser.request("GET", url)
            url = location(headers) if status == 302 else url
    log["flows that did not finish in 20 steps"] += 1


def annotator_work(port: int, login: dict, words: list, objects: list, n: int, retries, acks, log):
    """Create n one-word mentions, recording each acknowledged id."""
    browser = Browser(port, retries, log)
    browser.headers = login
    for index in range(n):
        utterance, start, end, text = words[index]
        body = json.dumps(
            {
                "utterance": utterance,
                "start": start,
                "end": end,
                "text": text,
                "objects": [objects[index % len(objects)]],
                "is_topic": False,
            }
        )
        status, _, payload, tries = browser.request(
            "POST", "/api/annotator/mentions/", body, kind="json"
        )
        if status == 201:
            acks["mentions"].append(json.loads(payload)["mention"]["id"])
        else:
            acks["mention refusals"].append((status, tries, payload[:120]))
        time.sleep(0.02)


def prepare_annotators(n: int) -> dict:
    """Create n annotators with a session and a CSRF token each (as benchmarks/annotator_load.py)."""

    from django.db import connections

    from studies.models import Study

    study = Study.objects.get(slug=SLUG)
    work = annotators_at_work(study, n, "crash-annotator-")
    connections.close_all()
    return work


def children(pid: int) -> list[int]:
    """Return the child processes of pid (gunicorn's workers of its master)."""
    with contextlib.suppress(OSError):
        return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    return []


def killer(server: dict, kills: int, interval: float, done: threading.Event, record: list):
    """Send SIGKILL kills times: a worker, then master and workers, in turn; restart the master."""
    for k in range(kills):
        if done.wait(interval):
            return
        master = server["process"]
        workers = children(master.pid)
        if k % 2 == 0 and workers:
            os.kill(workers[0], signal.SIGKILL)
            record.append(f"{time.strftime('%X')} SIGKILL worker {workers[0]}")
            continue
        for pid in [master.pid, *workers]:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        master.wait(10)
        for pid in workers:  # the workers are gone with the master: wait until they are
            for _ in range(50):
                if not Path(f"/proc/{pid}").exists():
                    break
                time.sleep(0.1)
        down = time.perf_counter()
        server["process"] = gunicorn_start(server["env"], **server["options"])
        record.append(
            f"{time.strftime('%X')} SIGKILL master {master.pid} and workers {workers}; "
            f"restarted in {time.perf_counter() - down:.1f} s"
        )


def compare(acks: dict) -> tuple[list[str], list[str]]:
    """Return (problems, facts): what the database holds against what was acknowledged."""
    from django.db import connections
    from django.db.models import Count

    from annotator.models import Mention
    from survey.models import Answer, Participant, State

    problems, facts = [], []
    participants = {
        p.worker_id: p
        for p in Participant.objects.filter(study__slug=SLUG, worker_id__startswith="crash")
    }
    stored = defaultdict(list)
    for answer in Answer.objects.filter(participant__in=participants.values()).select_related(
        "participant"
    ):
        chosen = tuple(sorted(answer.chosen))
        stored[(answer.participant.worker_id, answer.question)].append(chosen)
    for worker, question, chosen in acks["answers"]:
        found = stored.get((worker, question), [])
        if found != [chosen]:
            problems.append(f"answer {worker} {question}: acknowledged {chosen}, stored {found}")
    unacknowledged = len(stored) - len({(w, q) for w, q, _ in acks["answers"]})
    facts.append(
        f"answers: {len(acks['answers'])} acknowledged, {sum(map(len, stored.values()))} stored "
        f"({unacknowledged} stored whose acknowledgement was lost in a kill)"
    )
    for worker in acks["finished"]:
        if participants.get(worker) is None or participants[worker].state != State.COMPLETED:
            problems.append(f"{worker}: acknowledged as finished, not completed in the database")
    completed = sum(p.state == State.COMPLETED for p in participants.values())
    facts.append(
        f"flows: {len(acks['finished'])} acknowledged as finished, {completed} completed, "
        f"{len(participants)} participant rows"
    )
    counted = Counter(Mention.objects.filter(pk__in=acks["mentions"]).values_list("pk", flat=True))
    for pk in acks["mentions"]:
        if counted.get(pk) != 1:
            problems.append(f"mention {pk}: acknowledged, stored {counted.get(pk, 0)} times")
    twice = (
        Mention.objects.filter(annotator__username__startswith="crash-annotator-")
        .values("annotator", "utterance", "start", "end")
        .annotate(n=Count("pk"))
        .filter(n__gt=1)
    )
    problems += [f"span stored {row['n']} times: {row}" for row in twice]
    total = Mention.objects.filter(annotator__username__startswith="crash-annotator-").count()
    facts.append(
        f"mentions: {len(acks['mentions'])} acknowledged, {total} stored; refused "
        f"{Counter((s, t > 1) for s, t, _ in acks['mention refusals'])} ((status, retried))"
    )
    connections.close_all()
    return problems, facts


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--flows", type=int, default=60)
    parser.add_argument("--concurrency", type=int, default=15)
    parser.add_argument("--think", type=float, default=0.3, help="seconds between steps")
    parser.add_argument("--annotators", type=int, default=3)
    parser.add_argument("--mentions", type=int, default=80, help="mentions per annotator")
    parser.add_argument("--kills", type=int, default=6)
    parser.add_argument("--interval", type=float, default=3.0, help="seconds between kills")
    parser.add_argument("--retries", type=int, default=40)
    parser.add_argument("--workers", type=int, default=DEPLOYED_WORKERS)
    parser.add_argument(
        "--database-url", default="postgres://postgres@127.0.0.1:5432/givenness_sigkill_bench"
    )
    args = parser.parse_args()
    env = server_env(args.database_url)
    os.environ.update(
        {k: env[k] for k in ("DATABASE_URL", "DJANGO_SETTINGS_MODULE", "DEBUG", "SECRET_KEY")}
    )
    os.environ["ALLOWED_HOSTS"] = env["ALLOWED_HOSTS"]
    sys.path[:0] = [str(ROOT), str(ROOT / "benchmarks")]
    print(f"Setting up {args.database_url} ...", flush=True)
    setup_database(args.database_url)
    setup = prepare_annotators(args.annotators)
    if args.mentions > len(setup["words"]):
        raise SystemExit(f"at most {len(setup['words'])} mentions per annotator")

    log_path = Path(tempfile.mkdtemp()) / "access.log"
    options = {"port": free_port(), "workers": args.workers, "access_log": log_path}
    server = {"env": env, "options": options}
    server["process"] = gunicorn_start(env, **options)
    acks: dict = {"answers": [], "finished": set(), "mentions": [], "mention refusals": []}
    log: Counter = Counter()
    kills: list[str] = []
    done = threading.Event()
    # A hard stop if anything hangs: the clients' retries and timeouts bound the run already.
    signal.signal(signal.SIGALRM, lambda *_: os.killpg(server["process"].pid, signal.SIGKILL))
    signal.alarm(900)
    started = time.perf_counter()
    try:
        chaos = threading.Thread(
            target=killer, args=(server, args.kills, args.interval, done, kills)
        )
        chaos.start()
        with ThreadPoolExecutor(args.concurrency + args.annotators) as pool:
            futures = [
                pool.submit(
                    annotator_work, options["port"], login, setup["words"], setup["objects"],
                    args.mentions, args.retries, acks, log,
                )
                for login in setup["logins"]
            ] + [
                pool.submit(
                    participant_flow, options["port"], n, args.think, args.retries, acks, log
                )
                for n in range(args.flows)
            ]  # fmt: skip
            errors = []
            for future in futures:
                try:
                    future.result()
                except Exception as error:  # a client that gave up is reported, not hidden
                    errors.append(repr(error))
        done.set()
        chaos.join()
    finally:
        signal.alarm(0)
        gunicorn_stop(server["process"])
    elapsed = time.perf_counter() - started
    print(f"{args.flows} flows and {args.annotators} annotators in {elapsed:.1f} s; kills:")
    for line in kills:
        print(f"  {line}")
    print(f"client log: {dict(log)}")
    if errors:
        print(f"clients that gave up: {len(errors)}: {Counter(errors).most_common(5)}")
    problems, facts = compare(acks)
    for fact in facts:
        print(fact)
    for problem in problems:
        print(f"LOST OR DUPLICATED: {problem}")
    statuses = Counter(line.split()[2] for line in log_path.read_text().splitlines() if line)
    print(f"server answers by status (access log of every gunicorn run): {dict(statuses)}")
    ok = not problems and not errors
    print("no answer or annotation lost or duplicated" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
