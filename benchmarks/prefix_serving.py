"""Serving a cell's cut prefix against serving a stored file: server time per request.

Usage: .venv/bin/python benchmarks/prefix_serving.py [--requests 200] [--rounds 5]
[--database-url URL]. A fresh database (PostgreSQL if it can be reached, else SQLite) gets the
demo study ofai-tube from its bundle, a probe point after "insert it" in m1's second utterance
and a recording of m1 whose words are timed (a tone, as the tests make it). This process then
imports the WSGI application as a worker does (DEBUG off) and, with Django's test Client, walks
two participants to the listen step: one in the cell m1 prefix 2 (its prefix cut from the
recording) and one in m2 prefix 1 (an utterance file). It times the first request of the cut
prefix (which cuts it), then, interleaved in rounds: the cut prefix through the participation,
the utterance file through the participation (the same checks), the same cut file stored as a
study medium through the public media view (a stored file, nothing checked) and the bare view.
"""

import argparse
import os
import shutil
import sys
import tempfile
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from serving import fresh_database, percentile, server_env

ROOT = Path(__file__).resolve().parents[1]
INSERT_IT = len("And insert it")
MEDIA = tempfile.mkdtemp(prefix="givenness-prefix-bench-")


def prepare(database_url: str) -> None:
    """Point Django at a fresh database and load the demo with a probe point and a recording."""
    os.environ.update(server_env(database_url, MEDIA_ROOT=MEDIA))
    sys.path[:0] = [*os.environ["PYTHONPATH"].split(os.pathsep), str(ROOT)]
    import django

    django.setup()
    from django.core.management import call_command

    from studies.bundles import study_import
    from studies.management.commands.seed_demo import DEMO_BUNDLE
    from studies.models import ProbePoint, Study
    from survey.services.cells import survey_settings_update
    from tests.studies.timed import timed_recording

    call_command("migrate", verbosity=0)
    study = study_import(directory=DEMO_BUNDLE, status=Study.LIVE)
    m1 = study.monologues.get(slug="m1")
    ProbePoint.objects.create(utterance=m1.utterances.get(order=2), offset=INSERT_IT)
    timed_recording(m1)
    survey_settings_update(study=study, memorise_seconds=0, replay_policy="unlimited")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--requests", type=int, default=200, help="per case")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--database-url")
    args = parser.parse_args()
    prepare(args.database_url or fresh_database("givenness_prefix_bench"))
    warnings.filterwarnings("ignore", message="No directory at")
    from django.core.files.base import ContentFile
    from django.core.files.storage import default_storage
    from django.db import connection
    from django.test import Client
    from django.test.utils import CaptureQueriesContext

    import config.wsgi  # noqa: F401  (a worker's start: views imported, routes built)
    from studies.models import Study
    from survey.models import Cell
    from tests.survey.factories import Walker

    study = Study.objects.get(slug="ofai-tube")

    def walker_in(monologue: str, prefix: int) -> Walker:
        Cell.objects.filter(study=study).update(active=False)
        Cell.objects.filter(study=study, monologue__slug=monologue, prefix=prefix).update(
            active=True
        )
        walker = Walker(study, Client(HTTP_HOST="127.0.0.1"))
        assert walker.consent().status_code == 302
        assert walker.memorise().status_code == 302
        return walker

    cut, spoken = walker_in("m1", 2), walker_in("m2", 1)
    Cell.objects.filter(study=study).update(active=True)
    first_started = time.perf_counter()
    page = cut.client.get(cut.url("listen"))
    first_cut_ms = 1000 * (time.perf_counter() - first_started)
    assert page.status_code == 200
    cut_cell = Cell.objects.get(pk=cut.refresh().cell_id)
    assert cut_cell.media, "the listen page made the cell's rendition"
    cut_url = cut.url("listen-audio", 2, "0.m4a")
    spoken_url = spoken.url("listen-audio", 1, "0.ogg")
    with cut_cell.media.open("rb") as rendition:
        data = rendition.read()
    # Beside the scene (public): audio folders are for the signed-in only.
    stored = default_storage.save("studies/ofai-tube/stored-copy.m4a", ContentFile(data))
    plain = Client(HTTP_HOST="127.0.0.1")

    def fetch(client: Client, url: str) -> tuple[float, int, int]:
        with CaptureQueriesContext(connection) as queries:
            started = time.perf_counter()
            response = client.get(url)
            size = len(b"".join(response) if response.streaming else response.content)
            elapsed = 1000 * (time.perf_counter() - started)
            response.close()
        if response.status_code != 200:
            sys.exit(f"{url}: {response.status_code}")
        return elapsed, len(queries), size

    cases = {
        "cut prefix, through the participation": lambda: fetch(cut.client, cut_url),
        "utterance file, through the participation": lambda: fetch(spoken.client, spoken_url),
        "the same cut file as a stored medium (public media view)": lambda: fetch(
            plain, f"/media/{stored}"
        ),
        "bare view": lambda: fetch(plain, "/bench/bare/"),
    }
    times: dict[str, list[float]] = {name: [] for name in cases}
    facts: dict[str, tuple[int, int]] = {}
    for case in cases.values():
        case()  # each case's first request, kept out of the figures
    for _ in range(args.rounds):
        for name, case in cases.items():
            for _ in range(max(1, args.requests // args.rounds)):
                elapsed, queries, size = case()
                times[name].append(elapsed)
                facts[name] = (queries, size)
    # The first cut, timed on its own: a second cell's rendition made from the listen page.
    from survey.services.cells import cell_rendition_ensure

    other = Cell.objects.get(study=study, monologue__slug="m1", prefix=3, question_order="")
    started = time.perf_counter()
    cell_rendition_ensure(cell=other)
    cutting_ms = 1000 * (time.perf_counter() - started)
    print(
        f"{connection.vendor}, {os.cpu_count()} CPUs, load average "
        f"{' '.join(f'{x:.1f}' for x in os.getloadavg())}; {len(times['bare view'])} requests a "
        f"case after its first; cutting a cell's prefix once: {cutting_ms:.0f} ms "
        f"(the listen page that cut the first one: {first_cut_ms:.0f} ms)"
    )
    print("| served | median ms | p95 ms | SQL statements | bytes |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for name, ms in times.items():
        queries, size = facts[name]
        print(
            f"| {name} | {percentile(ms, 50):.2f} | {percentile(ms, 95):.2f} | {queries} "
            f"| {size:,} |"
        )
    shutil.rmtree(MEDIA, ignore_errors=True)


if __name__ == "__main__":
    main()
