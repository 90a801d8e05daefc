"""Shared set-up of the modeling benchmarks: a throw-away database with a simulated run."""

import json
import os
import random
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PASSWORD = "bench-password-1"


def environment(database_url: str, media: str) -> dict:
    env = dict(os.environ)
    env.update(
        DEBUG="0",
        SECRET_KEY="benchmark-only-secret-key-not-for-production-use-0123456789",
        DATABASE_URL=database_url,
        CONN_MAX_AGE="60",  # as the deployment in docs/deploy.md: no new connection per request
        MEDIA_ROOT=media,
        SECURE_SSL_REDIRECT="0",
        SESSION_COOKIE_SECURE="0",
        CSRF_COOKIE_SECURE="0",
        WHITENOISE_USE_FINDERS="1",
        LOG_LEVEL="WARNING",
        DJANGO_SETTINGS_MODULE="bench_settings",
        PYTHONPATH=f"{ROOT / 'benchmarks'}:{ROOT}",
    )
    return env


def prepare(*, n_objects: int, database_url: str | None, demo: bool = False) -> tuple[dict, dict]:
    """Migrate a fresh database, import a simulated study and return (env, facts).

    With demo, load the demo study instead, as `make run` does: three annotators' submissions,
    so a run also computes their agreement, and 158 simulated participants.
    """
    folder = tempfile.mkdtemp(prefix="givenness-bench-")
    database_url = database_url or f"sqlite:///{folder}/bench.sqlite3"
    env = environment(database_url, f"{folder}/media")
    python = sys.executable
    subprocess.run(
        [python, "manage.py", "migrate", "--noinput", "-v", "0"], cwd=ROOT, env=env, check=True
    )
    if demo:
        subprocess.run(
            [python, "manage.py", "seed_demo", "-v", "0"],
            cwd=ROOT, env={**env, "DEBUG": "1"}, check=True, stdout=subprocess.DEVNULL,
        )  # fmt: skip
        make_study = """
from studies.models import Study
study = Study.objects.get(slug="ofai-tube")
run = study.model_runs.get()
"""
    else:
        make_study = f"""
from modeling.engine.io import read_linguistic, read_responses, write_engine_csvs
from modeling.engine.simulate import simulate_study
from modeling.imports import engine_data_import
from modeling.services import model_run_create
sim = simulate_study(n_objects={n_objects}, n_annotators=1, annotator_noise=0.0, seed=1)
paths = write_engine_csvs(sim.linguistic, sim.responses, {folder!r})
study, _, _ = engine_data_import(slug="bench", linguistic=read_linguistic(paths[0]),
                                 responses=read_responses(paths[1]), create=True)
run = model_run_create(study=study, bootstrap=0)
"""
    script = (
        make_study
        + f"""
import json
from django.contrib.auth.models import Group, User
from rest_framework.authtoken.models import Token
user = User.objects.create_user("bench", password={PASSWORD!r}, is_staff=True)
user.groups.add(Group.objects.get(name="researcher"))
token = Token.objects.create(user=user)
objects = list(study.scene_objects.values_list("slug", flat=True))
print(json.dumps({{"run": run.pk, "token": token.key, "objects": objects, "slug": study.slug}}))
"""
    )
    result = subprocess.run(
        [python, "manage.py", "shell", "-c", script],
        cwd=ROOT, env=env, check=True, capture_output=True, text=True,
    )  # fmt: skip
    return env, json.loads(result.stdout.strip().splitlines()[-1])


def observe_body(facts: dict, rng: random.Random) -> bytes:
    """Return an observe call's JSON: random beliefs of every object, two of them referred to."""
    objects = facts["objects"]
    beliefs = {}
    for obj in objects:
        raw = [rng.random() + 1e-3 for _ in range(3)]
        beliefs[obj] = [v / sum(raw) for v in raw]
    utterance = {rng.choice(objects): "T", rng.choice(objects): [0.0, 0.7, 0.3]}
    return json.dumps({"run": facts["run"], "beliefs": beliefs, "utterance": utterance}).encode()
