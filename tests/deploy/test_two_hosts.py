"""Two app hosts behind nginx on one PostgreSQL, media in S3: kill a host and a worker mid-run.

The deployment of docs/deploy.md on loopback: moto's S3 server as the object store, the site
file deploy/nginx-givenness.conf in front of two gunicorn instances (each with a temporary and
a media folder of its own, which stay empty), two `manage.py worker` processes, all with
MEDIA_STORAGE=s3 on the test database, through PgBouncer in transaction mode where installed. Participants, annotators and a researcher's model run
go through nginx while one gunicorn and the worker computing the run are killed with SIGKILL.
"""

import contextlib
import http.client
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from urllib.parse import urlencode, urlsplit

import pytest
from django.db import connection, connections
from django.utils import timezone

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))

import serving  # noqa: E402
import sigkill_flows  # noqa: E402

NGINX = shutil.which("nginx") or next(
    (p for p in ("/usr/sbin/nginx", "/usr/local/sbin/nginx") if Path(p).exists()), None
)
PGBOUNCER = shutil.which("pgbouncer") or next(
    (p for p in ("/usr/sbin/pgbouncer", "/usr/local/bin/pgbouncer") if Path(p).exists()), None
)
MOTO = shutil.which("moto_server", path=f"{Path(sys.executable).parent}:{os.environ['PATH']}")
BUCKET = "givenness-deploy-test"
SITE = ROOT / "deploy" / "nginx-givenness.conf"
FLOWS = 32
ANNOTATORS = 2
MENTIONS = 40
BOOTSTRAP = 20000

pytestmark = [
    pytest.mark.deploy,
    pytest.mark.postgres,
    pytest.mark.skipif(
        connection.vendor != "postgresql",
        reason="Several app hosts share one PostgreSQL database; run with "
        "DATABASE_URL=postgres://... (make test-deploy does).",
    ),
    pytest.mark.skipif(NGINX is None, reason="nginx is not installed (apt-get install nginx)"),
    pytest.mark.skipif(MOTO is None, reason="moto's S3 server is not installed (moto[server])"),
]


def _database_url() -> str:
    """Return the URL of the test database, for processes of their own."""
    db = connection.settings_dict
    password = f":{db['PASSWORD']}" if db["PASSWORD"] else ""
    return f"postgres://{db['USER']}{password}@{db['HOST']}:{db['PORT'] or 5432}/{db['NAME']}"


def _until(condition, *, timeout: float, what: str):
    """Wait until condition() is true (and return it), or fail saying what did not happen."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.2)
    pytest.fail(f"after {timeout} s: {what}")


def _listening(port: int) -> bool:
    with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), 0.2):
        return True
    return False


def site_for_test(port: int, upstreams: list[int], static_root: Path) -> str:
    """Return the deployment's site file on loopback: its upstreams, plain HTTP, these folders.

    Everything else (locations, proxy headers, body size, static files) is the file as shipped;
    each change must find what it replaces, so the site file cannot drift from this test.
    """
    site = SITE.read_text()
    changes = [
        (r"(?m)^    server 10\.0\.0\.11:8000 (.*)\n    server 10\.0\.0\.12:8000 .*\n",
         "".join(f"    server 127.0.0.1:{p} \\1\n" for p in upstreams)),
        (r"(?s)server \{\n    listen 80;.*?\n\}\n\n", ""),  # the redirect to HTTPS
        (r"    listen 443 ssl http2;\n    listen \[::\]:443 ssl http2;\n",
         f"    listen 127.0.0.1:{port};\n"),
        (r"(?m)^    ssl_.*\n", ""),
        (r"/srv/givenness/staticfiles/", f"{static_root}/"),
    ]  # fmt: skip
    for pattern, replacement in changes:
        site, count = re.subn(pattern, replacement, site)
        assert count, f"deploy/nginx-givenness.conf no longer has {pattern!r}"
    return site


def pgbouncer_start(database_url: str, folder: Path) -> tuple[subprocess.Popen, str]:
    """Start PgBouncer in transaction mode before the database; return it and its URL."""
    url = urlsplit(database_url)
    # A folder its own user may read (PgBouncer refuses to run as root).
    folder.chmod(0o755)
    port = serving.free_port()
    (folder / "users.txt").write_text(f'"{url.username}" "{url.password or ""}"\n')
    (folder / "pgbouncer.ini").write_text(
        f"[databases]\n* = host={url.hostname} port={url.port or 5432}\n"
        f"[pgbouncer]\nlisten_addr = 127.0.0.1\nlisten_port = {port}\nunix_socket_dir =\n"
        f"auth_type = trust\nauth_file = {folder}/users.txt\npool_mode = transaction\n"
        "max_client_conn = 200\ndefault_pool_size = 8\n"
        "ignore_startup_parameters = extra_float_digits,options\n"
    )
    for name in ("users.txt", "pgbouncer.ini"):
        (folder / name).chmod(0o644)
    user = []
    if os.geteuid() == 0:
        user = ["-u", "postgres" if _has_user("postgres") else "nobody"]
    process = subprocess.Popen(
        [PGBOUNCER, *user, str(folder / "pgbouncer.ini")],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    _until(lambda: _listening(port), timeout=20, what="PgBouncer did not listen")
    return process, url._replace(netloc=url.netloc.rsplit(":", 1)[0] + f":{port}").geturl()


def _has_user(name: str) -> bool:
    import pwd

    try:
        pwd.getpwnam(name)
    except KeyError:
        return False
    return True


def nginx_start(folder: Path, port: int, upstreams: list[int], static_root: Path):
    """Start nginx in the foreground with the site file; return its process once it listens."""
    (folder / "site.conf").write_text(site_for_test(port, upstreams, static_root))
    # Root's nginx workers would run as nobody, who may not read the test's folders.
    user = "user root;\n" if os.geteuid() == 0 else ""
    (folder / "nginx.conf").write_text(
        f"{user}worker_processes 1;\ndaemon off;\npid {folder}/nginx.pid;\n"
        f"error_log {folder}/error.log warn;\nevents {{ worker_connections 512; }}\n"
        f"http {{\n  include /etc/nginx/mime.types;\n  access_log {folder}/access.log;\n"
        + "".join(
            f"  {kind}_temp_path {folder}/{kind};\n"
            for kind in ("client_body", "proxy", "fastcgi", "uwsgi", "scgi")
        )
        + f"  include {folder}/site.conf;\n}}\n"
    )
    check = subprocess.run(
        [NGINX, "-t", "-p", str(folder), "-c", str(folder / "nginx.conf")],
        capture_output=True,
        text=True,
    )
    assert check.returncode == 0, check.stderr
    process = subprocess.Popen(
        [NGINX, "-p", str(folder), "-c", str(folder / "nginx.conf")], start_new_session=True
    )
    _until(lambda: _listening(port), timeout=20, what="nginx did not listen")
    return process


class Client(sigkill_flows.Browser):
    """A participant's or annotator's browser; a 502 (the host died while answering) is retried.

    nginx answers 502 when the host it had passed the request to died before answering: as
    after a cut connection, the browser sends the request again (the app takes a step once).
    Every participant recognises the scene, so that each completion counts in its cell's load.
    """

    def request(self, method, url, body=None, kind="form"):
        if method == "POST" and url.endswith("/attention/"):
            body = body.replace("choice=0", f"choice={_recognised(url)}")
        for _ in range(self.retries):
            status, headers, text, tries = super().request(method, url, body, kind)
            if status != 502:
                return status, headers, text, tries
            self.log[f"502 from nginx ({method}), retried"] += 1
            time.sleep(0.25)
        raise sigkill_flows.Unreachable(f"{method} {url}")


def _recognised(url: str) -> int:
    """Return the attention check's answer that passes at url: where the real scene is shown."""
    from survey.selectors.steps import attention_options
    from survey.views.participation import token_participant

    _, slug, _, token = url.strip("/").split("/")[:4]
    try:
        return attention_options(token_participant(slug, token)).index(None)
    finally:
        connections.close_all()  # this thread's connection: the hosts' work holds none open


@pytest.fixture
def deployment(transactional_db, settings, tmp_path):
    """Start the object store, two app hosts, two workers and nginx; stop them all after."""
    import boto3

    processes: list[subprocess.Popen] = []
    pgbouncer_folder = None

    def stop_all() -> None:
        for process in processes:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=30)

    try:
        s3_port = serving.free_port()
        processes.append(
            subprocess.Popen(
                [MOTO, "-H", "127.0.0.1", "-p", str(s3_port)],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                start_new_session=True,
            )
        )
        _until(lambda: _listening(s3_port), timeout=30, what="moto's S3 server did not listen")
        endpoint = f"http://127.0.0.1:{s3_port}"
        s3_env = {
            "MEDIA_STORAGE": "s3",
            "AWS_STORAGE_BUCKET_NAME": BUCKET,
            "AWS_S3_ENDPOINT_URL": endpoint,
            "AWS_S3_REGION_NAME": "us-east-1",
            "AWS_ACCESS_KEY_ID": "deploy-test",
            "AWS_SECRET_ACCESS_KEY": "deploy-test",
        }
        s3 = boto3.client(
            "s3",
            endpoint_url=endpoint,
            region_name="us-east-1",
            aws_access_key_id="deploy-test",
            aws_secret_access_key="deploy-test",
        )
        s3.create_bucket(Bucket=BUCKET)
        settings.STORAGES = {
            **settings.STORAGES,
            "default": {
                "BACKEND": "studies.storage.S3MediaStorage",
                "OPTIONS": {
                    "bucket_name": BUCKET,
                    "endpoint_url": endpoint,
                    "region_name": "us-east-1",
                    "access_key": "deploy-test",
                    "secret_key": "deploy-test",
                    "file_overwrite": False,
                },
            },
        }
        material = _material(tmp_path)

        # The hosts and workers reach PostgreSQL through PgBouncer in transaction mode where it
        # is installed, as docs/deploy.md allows; the test itself connects directly.
        database_url, pooled = _database_url(), {}
        if PGBOUNCER is not None:
            pgbouncer_folder = Path(tempfile.mkdtemp(prefix="givenness-pgbouncer-"))
            bouncer, database_url = pgbouncer_start(database_url, pgbouncer_folder)
            processes.append(bouncer)
            pooled = {"PGBOUNCER_TRANSACTION_POOLING": "1"}
        static_root = tmp_path / "static"
        environment = serving.server_env(
            database_url,
            **pooled,
            **s3_env,
            DJANGO_SETTINGS_MODULE="config.settings",
            # The sessions the test signs in are the hosts' sessions.
            SECRET_KEY=settings.SECRET_KEY,
            PYTHONPATH=str(ROOT),
            STATIC_ROOT=str(static_root),
            TRUSTED_PROXIES="1",
            THROTTLE_API_USER="1000/second",
            COMPUTATION_HEARTBEAT_SECONDS="1",
            TASKS_BACKEND="django_tasks_db.DatabaseBackend",
        )
        for variable in ("DJANGO_ALLOW_ASYNC_UNSAFE", "TMPDIR", "MEDIA_ROOT"):
            environment.pop(variable, None)
        # The deployment's step: static files collected once, served by nginx.
        collected = subprocess.run(
            [sys.executable, "manage.py", "collectstatic", "--noinput", "-v", "0"],
            cwd=ROOT,
            env=environment,
            capture_output=True,
            text=True,
        )
        assert collected.returncode == 0, collected.stderr

        hosts = []
        for name in ("a", "b"):
            # Each host's own disk: a temporary folder and a media folder, both left empty.
            disk = {"TMPDIR": tmp_path / f"{name}-tmp", "MEDIA_ROOT": tmp_path / f"{name}-media"}
            for folder in disk.values():
                folder.mkdir()
            env = {**environment, **{k: str(v) for k, v in disk.items()}}
            port = serving.free_port()
            log = tmp_path / f"{name}-access.log"
            process = serving.gunicorn_start(env, port=port, workers=2, access_log=log)
            processes.append(process)
            hosts.append({"name": name, "port": port, "process": process, "disk": disk})
        for host in hosts:
            _until(lambda h=host: _listening(h["port"]), timeout=60, what="gunicorn did not start")

        workers = []
        for name in ("worker-1", "worker-2"):
            disk = tmp_path / f"{name}-tmp"
            disk.mkdir()
            log = (tmp_path / f"{name}.log").open("w")
            command = ["manage.py", "worker", "--no-reload", "--no-startup-delay"]
            process = subprocess.Popen(
                [sys.executable, *command, "--interval", "0.2", "--worker-id", name],
                cwd=ROOT,
                env={**environment, "TMPDIR": str(disk), "MEDIA_ROOT": str(disk / "media")},
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
            processes.append(process)
            workers.append(process)

        nginx_port = serving.free_port()
        (tmp_path / "nginx").mkdir()
        upstreams = [h["port"] for h in hosts]
        processes.append(nginx_start(tmp_path / "nginx", nginx_port, upstreams, static_root))
        connections.close_all()
        yield {
            "port": nginx_port,
            "hosts": hosts,
            "workers": workers,
            "s3": s3,
            "material": material,
            "logs": tmp_path,
            "pgbouncer": PGBOUNCER is not None,
        }
    finally:
        stop_all()
        connections.close_all()
        if pgbouncer_folder is not None:
            shutil.rmtree(pgbouncer_folder, ignore_errors=True)


def _material(folder: Path) -> dict:
    """Import the demo study (live, for participants and annotators) and a data set to model."""
    from django.contrib.auth.models import Group, User

    from core.roles import RESEARCHER
    from modeling.engine.io import read_linguistic, read_responses, write_engine_csvs
    from modeling.engine.simulate import simulate_study
    from modeling.imports import engine_data_import
    from studies.bundles import study_import
    from studies.management.commands.seed_demo import DEMO_BUNDLE
    from studies.memberships import study_owner_give
    from survey.models import Cell, SurveySettings
    from survey.services.cells import cells_sync

    demo = study_import(directory=DEMO_BUNDLE, status="live")
    SurveySettings.objects.create(
        study=demo,
        memorise_seconds=0,
        target_per_cell=1000,
        prolific_code_valid="DEPLOYOK",
        prolific_code_excluded="DEPLOYEX",
        prolific_code_technical="DEPLOYTP",
    )
    cells_sync(study=demo)
    # Participants continue without waiting for the recording to end (no browser plays it).
    Cell.objects.filter(study=demo).update(audio_seconds=0)

    researcher = User.objects.create_user("deploy-researcher", password=None)
    researcher.groups.add(Group.objects.get(name=RESEARCHER))
    data = simulate_study(n_annotators=1, annotator_noise=0.0, n_participants=158, seed=3)
    linguistic, responses = write_engine_csvs(data.linguistic, data.responses, folder)
    modelled, _, _ = engine_data_import(
        slug="sim",
        linguistic=read_linguistic(linguistic),
        responses=read_responses(responses),
        create=True,
    )
    study_owner_give(study=modelled, owner=researcher)
    study_owner_give(study=demo, owner=researcher)
    return {
        "demo": demo,
        "modelled": modelled,
        "researcher": serving.session_headers(researcher),
        "annotators": sigkill_flows.prepare_annotators(ANNOTATORS),
    }


def _researcher_post(port: int, headers: dict, url: str, fields: dict) -> tuple[int, dict]:
    """POST a form as the signed-in researcher through nginx; return (status, headers)."""
    connection_ = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    try:
        connection_.request(
            "POST",
            url,
            body=urlencode(fields),
            headers={
                "Host": "127.0.0.1",
                "Content-Type": "application/x-www-form-urlencoded",
                **headers,
            },
        )
        response = connection_.getresponse()
        response.read()
        return response.status, dict(response.getheaders())
    finally:
        connection_.close()


def _get(port: int, url: str, headers: dict | None = None) -> tuple[int, dict, bytes]:
    connection_ = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    try:
        connection_.request("GET", url, headers={"Host": "127.0.0.1", **(headers or {})})
        response = connection_.getresponse()
        return response.status, dict(response.getheaders()), response.read()
    finally:
        connection_.close()


def _run_fields(study) -> dict:
    from modeling.forms import ModelRunForm

    form = ModelRunForm(study=study)
    fields = {name: field.initial for name, field in form.fields.items()}
    return {**{k: v for k, v in fields.items() if v is not None}, "bootstrap": BOOTSTRAP}


def test_two_hosts_lose_nothing_when_a_host_and_a_worker_are_killed(deployment, monkeypatch):
    from annotator.models import Mention
    from modeling.models import ModelRun
    from survey.models import Participant
    from survey.selectors.dashboard import cell_loads

    port, material = deployment["port"], deployment["material"]
    demo, modelled = material["demo"], material["modelled"]

    # Static files come from nginx's folder, pages from the hosts.
    status, headers, _ = _get(port, "/static/site.css")
    assert status == 200 and "max-age=604800" in headers.get("Cache-Control", "")
    assert _get(port, "/accounts/login/")[0] == 200

    # The researcher queues a long model run; one of the workers takes it.
    run_url = f"/modeling/{modelled.slug}/runs/"
    status, headers = _researcher_post(port, material["researcher"], run_url, _run_fields(modelled))
    assert status == 302 and "/runs/" in headers["Location"], headers
    run = _until(
        lambda: ModelRun.objects.filter(study=modelled, status="running").first(),
        timeout=60,
        what="no worker took the model run",
    )
    workers = {process.pid: process for process in deployment["workers"]}
    computing = workers[int(run.worker.rsplit(":", 1)[1])]
    [survivor] = [p for p in workers.values() if p is not computing]

    monkeypatch.setattr(sigkill_flows, "Browser", Client)
    acks: dict = {"answers": [], "finished": set(), "mentions": [], "mention refusals": []}
    log: Counter = Counter()
    setup = material["annotators"]
    killed: list[str] = []

    def chaos() -> None:
        time.sleep(0.5)
        # The computing worker first, while its run computes: the run must end on the other.
        os.killpg(computing.pid, signal.SIGKILL)
        computing.wait(timeout=10)
        status = ModelRun.objects.get(pk=run.pk).status
        connections.close_all()
        killed.append(f"worker {computing.pid} ({status})")
        time.sleep(2.5)
        host = deployment["hosts"][0]
        os.killpg(host["process"].pid, signal.SIGKILL)
        killed.append(f"host {host['name']}")

    killer = threading.Thread(target=chaos)
    killer.start()
    with ThreadPoolExecutor(16) as pool:
        futures = [
            pool.submit(
                sigkill_flows.annotator_work, port, login, setup["words"], setup["objects"],
                MENTIONS, 40, acks, log,
            )
            for login in setup["logins"]
        ] + [
            pool.submit(sigkill_flows.participant_flow, port, n, 0.3, 40, acks, log)
            for n in range(FLOWS)
        ]  # fmt: skip
        for future in futures:
            future.result()
    killer.join()
    assert killed == [f"worker {computing.pid} (running)", "host a"]

    # Every acknowledged answer, finished flow and mention is stored, once.
    problems, facts = sigkill_flows.compare(acks)
    print(*facts, f"clients: {dict(log)}", sep="\n")  # shown with -rP: what the kills cost
    assert problems == [], "\n".join(problems + facts)
    assert len(acks["finished"]) == FLOWS, (facts, dict(log))
    assert len(acks["mentions"]) == ANNOTATORS * MENTIONS, (facts, acks["mention refusals"])
    assert Mention.objects.filter(pk__in=acks["mentions"]).count() == len(acks["mentions"])
    # The cells stay balanced within one, whichever host took each consent.
    counts = cell_loads(study=demo, now=timezone.now())
    assert Participant.objects.filter(study=demo, attention_passed=True).count() == FLOWS
    assert sum(counts.values()) == FLOWS
    assert max(counts.values()) - min(counts.values()) <= 1, counts
    assert not log.get("flows that did not finish in 20 steps")
    assert not [k for k in log if k.startswith("5") and not k.startswith("502")], dict(log)

    # The killed worker's run is failed by the survivor once its heartbeat stops; asked for
    # again through nginx, it is computed by the other worker.
    _until(
        lambda: ModelRun.objects.filter(pk=run.pk, status="failed").exists(),
        timeout=30,
        what="the killed worker's run was not failed",
    )
    status, headers = _researcher_post(port, material["researcher"], run_url, _run_fields(modelled))
    assert status == 302 and "/runs/" in headers["Location"], headers
    _until(
        lambda: ModelRun.objects.filter(pk=run.pk, status="finished").exists(),
        timeout=120,
        what="the run did not finish on the other worker",
    )
    run.refresh_from_db()
    assert run.worker.endswith(f":{survivor.pid}")
    report = f"/modeling/{modelled.slug}/runs/{run.pk}/"
    status, _, _ = _get(port, report, material["researcher"])
    assert status == 200

    # The researcher's export reads the answers with QuerySet.iterator(): a client-side
    # cursor behind PgBouncer, whose rows are every completed participant's.
    status, _, csv = _get(port, f"/survey/{demo.slug}/export/responses/", material["researcher"])
    assert status == 200
    assert len({line.split(",")[0] for line in csv.decode().splitlines()[1:]}) == FLOWS

    # Media went to the bucket, and no host kept anything on its own disk.
    keys = {
        item["Key"] for item in deployment["s3"].list_objects_v2(Bucket=BUCKET).get("Contents", [])
    }
    assert demo.scene.image.name in keys
    for host in deployment["hosts"]:
        for folder in host["disk"].values():
            assert [p for p in folder.rglob("*") if p.is_file()] == [], folder

    # The backup of docs/deploy.md: pg_dump's archive restores into an empty database with
    # every answer and mention, and the media its rows name are in the bucket.
    _backup_restores(deployment["logs"] / "givenness.dump", keys)


def _backup_restores(dump: Path, keys: set[str]) -> None:
    """Dump the database with pg_dump, restore it into a new one, compare its rows."""
    import psycopg

    from annotator.models import Mention
    from studies.models import Scene, Utterance
    from survey.models import Answer

    if shutil.which("pg_dump") is None or shutil.which("pg_restore") is None:
        pytest.skip("pg_dump and pg_restore are not installed (postgresql-client)")
    source = _database_url()
    subprocess.run(["pg_dump", "--format=custom", f"--file={dump}", source], check=True)
    name = f"{connection.settings_dict['NAME']}_restored"
    server = source.rsplit("/", 1)[0]
    with psycopg.connect(f"{server}/postgres", autocommit=True) as admin:
        admin.execute(f'DROP DATABASE IF EXISTS "{name}"')
        admin.execute(f'CREATE DATABASE "{name}"')
    try:
        subprocess.run(
            ["pg_restore", "--no-owner", f"--dbname={server}/{name}", str(dump)], check=True
        )
        with psycopg.connect(f"{server}/{name}") as restored:
            for model in (Answer, Mention):
                table = model._meta.db_table
                [count] = restored.execute(f'SELECT count(*) FROM "{table}"').fetchone()
                assert count == model.objects.count(), table
            names = [
                row[0]
                for model, column in ((Scene, "image"), (Utterance, "audio"))
                for row in restored.execute(
                    f'SELECT "{column}" FROM "{model._meta.db_table}" WHERE "{column}" <> %s',
                    [""],
                )
            ]
        assert names and set(names) <= keys
    finally:
        with psycopg.connect(f"{server}/postgres", autocommit=True) as admin:
            admin.execute(f'DROP DATABASE IF EXISTS "{name}"')
