"""Schemathesis over /api/schema/ with each role's token: server errors (5xx) per endpoint.

Installs schemathesis in a throwaway virtual environment outside the project
(``--venv``, default /tmp/schemathesis-venv; it is no project dependency), creates a fresh
PostgreSQL database, migrates it and runs seed_demo with the demo accounts, makes a model run
of the demo study (so the engine endpoints have a run to serve), creates an API token for each
role (researcher, annotator, robot when that group exists, and a user with no role), and starts
gunicorn with DEBUG off on a free port of 127.0.0.1. It then downloads the schema and runs
``schemathesis run`` once per token against 127.0.0.1 only, with ``--max-examples`` cases per
operation and a hard time limit per run (``--timeout``), so it always stops by itself.

It prints, per role, the cases schemathesis reports and the requests gunicorn answered, then
every 5xx answer by endpoint (from gunicorn's access log, the server's own account) and
schemathesis' reproduction of each failure (a curl command). The reports (JUnit, NDJSON,
schemathesis' output, the access log) are kept in ``--out``.

    .venv/bin/python benchmarks/schemathesis_run.py [--max-examples 100] [--timeout 900]
"""

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
import urllib.request
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from serving import DEPLOYED_WORKERS, ROOT, fresh_database, gunicorn, server_env

SCHEMATHESIS = "schemathesis>=4,<5"


def ensure_schemathesis(venv: Path) -> Path:
    """Return the schemathesis command of venv, creating the environment first if needed."""
    command = venv / "bin" / "schemathesis"
    if not command.exists():
        print(f"Installing {SCHEMATHESIS} into {venv} ...", flush=True)
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        subprocess.run([str(venv / "bin" / "pip"), "install", "--quiet", SCHEMATHESIS], check=True)
    return command


def prepare() -> dict[str, str]:
    """Migrate, seed the demo with its accounts, make a model run; return {role: token key}."""
    import django

    django.setup()
    from django.conf import settings
    from django.contrib.auth.models import Group, User
    from django.core.management import call_command
    from django.db import connections
    from rest_framework.authtoken.models import Token

    from core.roles import ANNOTATOR, RESEARCHER
    from modeling.models import ModelRun
    from modeling.services.runs import model_run_create
    from studies.models import Study

    call_command("migrate", verbosity=0)
    settings.DEBUG = True  # seed_demo creates the demo accounts only with DEBUG on
    call_command("seed_demo", stdout=open(os.devnull, "w"))  # noqa: SIM115
    settings.DEBUG = False
    study = Study.objects.get(slug="ofai-tube")
    if not ModelRun.objects.filter(study=study).exists():
        model_run_create(study=study, bootstrap=50)
    users = {
        "researcher": User.objects.filter(groups__name=RESEARCHER).order_by("pk").first(),
        "annotator": User.objects.filter(groups__name=ANNOTATOR).order_by("pk").first(),
    }
    robot = Group.objects.filter(name="robot").first()
    if robot is not None:
        user, _ = User.objects.get_or_create(username="schemathesis-robot")
        user.groups.add(robot)
        users["robot"] = user
    users["no role"], _ = User.objects.get_or_create(username="schemathesis-nobody")
    tokens = {role: Token.objects.get_or_create(user=user)[0].key for role, user in users.items()}
    connections.close_all()
    return tokens


def template(path: str, templates: list[tuple[re.Pattern, str]]) -> str:
    """Return the schema's path template that path matches (or path itself)."""
    for pattern, name in templates:
        if pattern.fullmatch(path):
            return name
    return path


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--max-examples", type=int, default=100, help="cases per operation")
    parser.add_argument("--timeout", type=int, default=900, help="seconds per role, at most")
    parser.add_argument("--workers", type=int, default=DEPLOYED_WORKERS, help="gunicorn workers")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--venv", type=Path, default=Path("/tmp/schemathesis-venv"))
    parser.add_argument("--out", type=Path, default=None, help="folder for the reports")
    args = parser.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="schemathesis-"))
    out.mkdir(parents=True, exist_ok=True)
    schemathesis = ensure_schemathesis(args.venv)
    version = subprocess.run(
        [str(schemathesis), "--version"], capture_output=True, text=True, check=True
    ).stdout.strip()

    env = server_env(fresh_database("givenness_schemathesis"))
    os.environ.update({k: env[k] for k in ("DATABASE_URL", "DJANGO_SETTINGS_MODULE", "DEBUG")})
    os.environ.update({k: env[k] for k in ("SECRET_KEY", "ALLOWED_HOSTS")})
    sys.path[:0] = [str(ROOT), str(ROOT / "benchmarks")]
    tokens = prepare()
    access_log = out / "access.log"
    total_cases = 0
    errors: Counter = Counter()
    summary = []
    with gunicorn(
        env, workers=args.workers, threads=1, timeout=args.timeout * 5, access_log=access_log
    ) as port:
        base = f"http://127.0.0.1:{port}"
        request = urllib.request.Request(
            f"{base}/api/schema/?format=json",
            headers={
                "Authorization": f"Token {tokens['researcher']}",
                "Accept": "application/json",
            },
        )
        with urllib.request.urlopen(request, timeout=30) as response:
            schema = json.loads(response.read())
        (out / "schema.json").write_text(json.dumps(schema), encoding="utf-8")
        operations = [
            (method.upper(), path)
            for path, item in schema["paths"].items()
            for method in item
            if method in {"get", "put", "post", "patch", "delete"}
        ]
        templates = [
            (re.compile(re.sub(r"\\\{[^}]+\\\}", "[^/]+", re.escape(path))), path)
            for path in schema["paths"]
        ]
        print(
            f"{version}; gunicorn on {base} ({args.workers} workers, DEBUG off); "
            f"{len(operations)} operations; {args.max_examples} cases per operation at most",
            flush=True,
        )
        for role, key in tokens.items():
            start = access_log.stat().st_size if access_log.exists() else 0
            name = role.replace(" ", "-")
            command = [
                str(schemathesis), "run", str(out / "schema.json"), "--url", base,
                "--header", f"Authorization: Token {key}",
                "--max-examples", str(args.max_examples), "--seed", str(args.seed),
                "--phases", "examples,coverage,fuzzing", "--checks", "not_a_server_error",
                "--request-timeout", "30", "--workers", "1", "--no-shrink",
                "--report", "junit,ndjson", "--report-dir", str(out / name),
            ]  # fmt: skip
            started = time.perf_counter()
            try:
                run = subprocess.run(
                    command, capture_output=True, text=True, timeout=args.timeout, cwd=out
                )
                output, code = run.stdout + run.stderr, run.returncode
            except subprocess.TimeoutExpired as expired:
                output = (expired.stdout or b"").decode() + "\n[stopped at the time limit]"
                code = "timeout"
            elapsed = time.perf_counter() - started
            (out / f"{name}.txt").write_text(output, encoding="utf-8")
            time.sleep(1)  # gunicorn writes its access log lines after answering
            with access_log.open("rb") as log:
                log.seek(start)
                lines = [line.split() for line in log.read().decode().splitlines()]
            answered = Counter(fields[2] for fields in lines if len(fields) == 4)
            for fields in lines:
                if len(fields) == 4 and fields[2].startswith("5"):
                    errors[(role, fields[2], fields[0], template(fields[1], templates))] += 1
            cases = re.search(r"Test cases:\s*(\d+) generated", output)
            n = int(cases.group(1)) if cases else sum(answered.values())
            total_cases += n
            summary.append(
                f"{role:<11} cases {n:>6} ({'schemathesis' if cases else 'requests'}), "
                f"requests answered {sum(answered.values()):>6} {dict(sorted(answered.items()))}, "
                f"exit {code}, {elapsed:.0f} s"
            )
            print(summary[-1], flush=True)
    print(f"\n{total_cases} cases in all over {len(tokens)} roles; reports in {out}")
    if errors:
        print("5xx answers (role, status, method, endpoint): count")
        for (role, status, method, path), n in sorted(errors.items()):
            print(f"  {role:<11} {status} {method} {path}: {n}")
        print("schemathesis' reproductions of the failures:")
        for role in tokens:
            text = (out / f"{role.replace(' ', '-')}.txt").read_text(encoding="utf-8")
            for line in text.splitlines():
                if line.strip().startswith("curl "):
                    print(f"  [{role}] {line.strip()}")
    else:
        print("0 server errors (5xx)")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
