"""Benchmark of saving a hotspot edit (POST /studies/<slug>/objects/<pk>/polygon/) on gunicorn.

Usage: .venv/bin/python benchmarks/builder_save.py [--objects 20] [--saves 600] [--editors 1]
[--workers N] [--database-url URL]. A fresh PostgreSQL database (SQLite if PostgreSQL cannot be
reached) gets a study whose scene has --objects hotspots, and a signed-in researcher; each
editor saves a slightly moved polygon of one object after another, as the editor does after
every finished edit (each save also checks every pair of hotspots for overlap). The same run
measures two floors on the same server: a bare view (the server alone) and a view inserting one
row in a transaction (the least any save costs). Server time is gunicorn's own, from its log.
The budget is p95 < 50 ms of server time.
"""

import argparse
import http.client
import json
import random
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from serving import (
    DEPLOYED_WORKERS,
    ROOT,
    fresh_database,
    gunicorn,
    percentile,
    server_env,
    server_times,
)

BARE = "/bench/bare/"
BARE_WRITE = "/bench/bare-write/"
BUDGET_MS = 50.0

SETUP = """
import json
from django.contrib.auth.models import Group, User
from django.core.files.base import ContentFile
from studies.models import Scene, SceneObject, Study
from serving import session_headers

study = Study.objects.create(slug="bench-builder", title="Builder benchmark")
scene = Scene(study=study, width=1600, height=1200)
svg = b'<svg xmlns="http://www.w3.org/2000/svg" width="1600" height="1200"/>'
scene.image.save("scene.svg", ContentFile(svg), save=True)
ids = []
for index in range({n}):
    x, y = (index % 5) * 0.2 + 0.02, (index // 5) * 0.2 + 0.02
    square = [[x, y], [x + 0.12, y], [x + 0.12, y + 0.12], [x, y + 0.12]]
    ids.append(SceneObject.objects.create(
        study=study, slug=f"object-{{index}}", label=f"Object {{index}}", order=index + 1,
        polygon=square).pk)
user = User.objects.create_user("bench-researcher", password=None)
user.groups.add(Group.objects.get(name="researcher"))
print(json.dumps({{"ids": ids, "headers": session_headers(user), "slug": study.slug}}))
"""


def editor(port, facts, n, seed, errors, path=None):
    """Save n moved polygons one after another (or GET path n times)."""
    rng = random.Random(seed)
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    headers = {**facts["headers"], "Content-Type": "application/json", "Host": "127.0.0.1"}
    for _ in range(n):
        if path:
            connection.request("GET", path, headers=headers)
        else:
            index = rng.randrange(len(facts["ids"]))
            x, y = (index % 5) * 0.2 + 0.02 + rng.random() * 0.05, (index // 5) * 0.2 + 0.02
            polygon = [[x, y], [x + 0.12, y], [x + 0.1, y + 0.12], [x, y + 0.1]]
            url = f"/studies/{facts['slug']}/objects/{facts['ids'][index]}/polygon/"
            connection.request("POST", url, body=json.dumps({"polygon": polygon}), headers=headers)
        try:
            response = connection.getresponse()
            body = response.read()
        except OSError as error:  # a timed-out or dropped connection: count it and go on
            errors.append(f"{type(error).__name__}: {error}")
            connection.close()
            continue
        if response.status != 200:
            errors.append(f"{response.status}: {body[:200]!r}")


def run(port, facts, editors, n, errors, path=None):
    threads = [
        threading.Thread(target=editor, args=(port, facts, n, seed, errors, path))
        for seed in range(editors)
    ]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--objects", type=int, default=20)
    parser.add_argument("--saves", type=int, default=600, help="per editor")
    parser.add_argument("--editors", type=int, default=1, help="researchers saving at once")
    parser.add_argument("--workers", type=int, default=DEPLOYED_WORKERS)
    parser.add_argument("--database-url")
    args = parser.parse_args()
    database_url = args.database_url or fresh_database("givenness_builder_bench")
    folder = tempfile.mkdtemp(prefix="givenness-builder-bench-")
    env = server_env(database_url, MEDIA_ROOT=f"{folder}/media", LOG_LEVEL="WARNING")
    python = sys.executable
    subprocess.run(
        [python, "manage.py", "migrate", "--noinput", "-v", "0"], cwd=ROOT, env=env, check=True
    )
    result = subprocess.run(
        [python, "manage.py", "shell", "-c", SETUP.format(n=args.objects)],
        cwd=ROOT, env=env, check=True, capture_output=True, text=True,
    )  # fmt: skip
    facts = json.loads(result.stdout.strip().splitlines()[-1])
    access_log = f"{folder}/access.log"
    errors: list[str] = []
    with gunicorn(env, workers=args.workers, threads=1, access_log=access_log) as port:
        run(port, facts, 1, 30, [])  # warm every worker's connection and caches
        run(port, facts, args.editors, args.saves, errors)
        run(port, facts, args.editors, args.saves, errors, BARE_WRITE)
        run(port, facts, args.editors, args.saves, errors, BARE)
        time.sleep(0.5)  # let gunicorn write its access log
    saves = [
        int(fields[3]) / 1000
        for fields in (line.split() for line in Path(access_log).read_text().splitlines())
        if len(fields) == 4 and fields[1].endswith("/polygon/") and fields[2] == "200"
    ][30:]
    floors = {path: server_times(access_log, path) for path in (BARE_WRITE, BARE)}
    print(
        f"hotspot save, {args.objects} objects, {args.editors} editor(s), gunicorn "
        f"{args.workers} sync workers, {database_url.split(':')[0]}, errors {len(errors)}"
    )
    for name, times in (("polygon save", saves), ("bare-write", floors[BARE_WRITE]),
                        ("bare", floors[BARE])):  # fmt: skip
        print(
            f"  {name:13} n {len(times):4}: server time p50 {percentile(times, 50):.1f} ms, "
            f"p95 {percentile(times, 95):.1f} ms, p99 {percentile(times, 99):.1f} ms"
        )
    p95 = percentile(saves, 95)
    print(f"  budget p95 < {BUDGET_MS:.0f} ms: {'met' if p95 < BUDGET_MS else 'MISSED'}")
    if errors:
        print("  first error:", errors[0])
        sys.exit(1)


if __name__ == "__main__":
    main()
