"""What every load benchmark needs: a free port, gunicorn running the project, percentiles."""

import contextlib
import os
import re
import runpy
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ACCESS_LOG_FORMAT = "%(m)s %(U)s %(s)s %(D)s"
# The deployment's worker count (gunicorn.conf.py): what the load benchmarks run by default.
DEPLOYED_WORKERS = runpy.run_path(str(ROOT / "gunicorn.conf.py"))["workers"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def gunicorn_start(
    env: dict,
    *,
    port: int,
    workers: int | None,
    threads: int = 1,
    access_log: str | Path | None = None,
) -> subprocess.Popen:
    """Start gunicorn on 127.0.0.1:port in a session of its own; return once it accepts.

    With workers None, gunicorn.conf.py alone sets the workers, threads, backlog and keep-alive.
    """
    logging = (
        ["--access-logfile", str(access_log), "--access-logformat", ACCESS_LOG_FORMAT]
        if access_log
        else []
    )
    concurrency = (
        []
        if workers is None
        else [
            "--workers", str(workers), "--threads", str(threads),
            "--worker-class", "gthread" if threads > 1 else "sync",
        ]
    )  # fmt: skip
    process = subprocess.Popen(
        [
            sys.executable, "-m", "gunicorn", "config.wsgi:application",
            "--bind", f"127.0.0.1:{port}", *concurrency,
            "--log-level", "warning", "--graceful-timeout", "5", *logging,
        ],
        cwd=ROOT, env=env, start_new_session=True,
    )  # fmt: skip
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), 0.2):
            break
        time.sleep(0.1)
    return process


def gunicorn_stop(process: subprocess.Popen) -> None:
    """Stop the gunicorn started by gunicorn_start (its whole process group)."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGTERM)
    try:
        process.wait(10)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
        process.wait(10)


@contextlib.contextmanager
def gunicorn(
    env: dict,
    *,
    workers: int | None,
    threads: int = 4,
    timeout: float = 600,
    access_log: str | Path | None = None,
):
    """Run gunicorn on a free port of 127.0.0.1 and stop it on exit (or after timeout seconds).

    With access_log, gunicorn writes "METHOD PATH STATUS MICROSECONDS" per request there.
    """
    process = gunicorn_start(
        env, port=(port := free_port()), workers=workers, threads=threads, access_log=access_log
    )
    # A hard stop even if the benchmark hangs.
    signal.signal(signal.SIGALRM, lambda *_: os.killpg(process.pid, signal.SIGTERM))
    signal.alarm(int(timeout))
    try:
        yield port
    finally:
        signal.alarm(0)
        gunicorn_stop(process)


def server_env(database_url: str, **extra: str) -> dict:
    """Return the environment of a benchmark's gunicorn: DEBUG off, plain HTTP on loopback."""
    return {
        **os.environ,
        "DATABASE_URL": database_url,
        "DJANGO_SETTINGS_MODULE": "bench_settings",
        "PYTHONPATH": os.pathsep.join([str(ROOT), str(ROOT / "benchmarks")]),
        "DEBUG": "0",
        "SECRET_KEY": "benchmark-only-secret-key-not-for-any-deployment-0123456789",
        "ALLOWED_HOSTS": "127.0.0.1",
        "SECURE_SSL_REDIRECT": "0",
        "SESSION_COOKIE_SECURE": "0",
        "CSRF_COOKIE_SECURE": "0",
        "SECURE_HSTS_SECONDS": "0",
        "CONN_MAX_AGE": "60",
        **extra,
    }


def session_headers(user) -> dict:
    """Return the headers of a browser signed in as user: its session and CSRF cookies."""
    from django.conf import settings
    from django.middleware.csrf import _get_new_csrf_string
    from django.test import Client

    client = Client()
    client.force_login(user)  # the session a log-in gives
    csrf = _get_new_csrf_string()
    session = client.cookies[settings.SESSION_COOKIE_NAME].value
    return {
        "Cookie": f"{settings.SESSION_COOKIE_NAME}={session}; {settings.CSRF_COOKIE_NAME}={csrf}",
        "X-CSRFToken": csrf,
    }


def annotators_at_work(study, n: int, prefix: str) -> dict:
    """Create n annotators signed in, with the study's words to underline and its object ids."""
    from django.contrib.auth.models import Group, User

    from core.roles import ANNOTATOR

    group = Group.objects.get(name=ANNOTATOR)
    logins = []
    for index in range(n):
        user = User.objects.create_user(f"{prefix}{index}", password=None)
        user.groups.add(group)
        logins.append(session_headers(user))
    words = [
        (u.id, m.start(), m.end(), m.group())
        for monologue in study.monologues.order_by("order").prefetch_related("utterances")
        for u in monologue.utterances.order_by("order")
        for m in re.finditer(r"[\w'-]+", u.text)
    ]
    objects = list(study.scene_objects.values_list("id", flat=True))
    return {"logins": logins, "words": words, "objects": objects}


def server_times(
    access_log: str | Path, path: str, status: str = "200", start: int = 0, end: int | None = None
) -> list[float]:
    """Return gunicorn's own time in ms of every `status` answer to path in the log's bytes."""
    with open(access_log, "rb") as log:
        log.seek(start)
        text = log.read(None if end is None else end - start).decode()
    return [
        int(fields[3]) / 1000
        for fields in (line.split() for line in text.splitlines())
        if len(fields) == 4 and fields[1] == path and fields[2] == status
    ]


def fresh_database(name: str) -> str:
    """Create a fresh PostgreSQL database, or fall back to a temporary SQLite file."""
    base = os.environ.get("BENCH_POSTGRES", "postgres://postgres@127.0.0.1:5432")
    try:
        import psycopg

        with psycopg.connect(f"{base}/postgres", autocommit=True, connect_timeout=3) as conn:
            conn.execute(f'DROP DATABASE IF EXISTS "{name}"')
            conn.execute(f'CREATE DATABASE "{name}"')
        return f"{base}/{name}"
    except Exception as error:
        print(f"PostgreSQL unavailable ({error}); using SQLite.", file=sys.stderr)
        return f"sqlite:///{tempfile.mkdtemp()}/bench.sqlite3"


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q / 100 * len(ordered)))]
