"""Erasure of one participant in a 20,000-participant study, by the service and by the page.

Usage: .venv/bin/python benchmarks/erasure_bench.py [--participants 20000] [--events 10]
[--erasures 20] [--database-url URL]. A fresh database (PostgreSQL if it can be reached, else
SQLite) gets the demo study ofai-tube and a crowd written in bulk: every participant completed
on Prolific in a cell, with two answers and --events logged events each (200,000 at the
defaults). Then, alternately, one participant is erased by participants_erase (the service: cell
and row locks, deletes, the audit record, the commit) and one by the researcher's confirmed POST
of the erase page (Django's test Client in this process, log-in session and all, after one
untimed request that warms the templates as a worker's start does). Each erasure
is checked: the id is gone from every participant row, and the study counts one fewer.
"""

import argparse
import os
import statistics
import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from serving import fresh_database, server_env

BATCH = 5000


def prepare(database_url: str, participants: int, events: int) -> None:
    """Point Django at a fresh database and write the demo study and its crowd."""
    os.environ.update(server_env(database_url))
    sys.path[:0] = os.environ["PYTHONPATH"].split(os.pathsep)
    import django

    django.setup()
    from django.core.management import call_command
    from django.db import connection
    from django.utils import timezone

    from studies.bundles import study_import
    from studies.management.commands.seed_demo import DEMO_BUNDLE
    from studies.models import Study
    from survey.models import Answer, Cell, Event, Participant, State
    from survey.services.cells import cells_sync

    call_command("migrate", verbosity=0)
    study = study_import(directory=DEMO_BUNDLE, status=Study.LIVE)
    cells = cells_sync(study=study)
    now = timezone.now()
    for start in range(0, participants, BATCH):
        rows = [
            Participant(
                study=study,
                token=f"bench-token-{i}",
                platform=Participant.Platform.PROLIFIC,
                worker_id=f"BENCHPID{i:08d}",
                platform_session_id=f"session-{i}",
                state=State.COMPLETED,
                cell=cells[i % len(cells)],
                question_order="q1-first",
                attention_passed=True,
                completion_code=f"GB{i:08d}",
                prolific_code="CVALID",
                age=30,
                gender="female",
                native_language="English",
                consent_at=now,
                completed_at=now,
            )
            for i in range(start, min(start + BATCH, participants))
        ]
        made = Participant.objects.bulk_create(rows)
        Answer.objects.bulk_create(
            Answer(participant=p, question=q, chosen=["tube-1"], answered_at=now)
            for p in made
            for q in ("q1", "q2")
        )
        Event.objects.bulk_create(
            Event(
                participant=p,
                step=State.LISTEN,
                kind=Event.Kind.PLAY,
                utterance=1,
                client_ms=float(k),
                server_at=now,
            )
            for p in made
            for k in range(events)
        )
    assert Cell.objects.filter(study=study).exists()
    if connection.vendor == "postgresql":  # the planner's statistics, as autovacuum would keep
        with connection.cursor() as cursor:
            cursor.execute("ANALYZE")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--participants", type=int, default=20_000)
    parser.add_argument("--events", type=int, default=10, help="per participant")
    parser.add_argument("--erasures", type=int, default=20, help="of each kind")
    parser.add_argument("--database-url")
    args = parser.parse_args()
    started = time.perf_counter()
    prepare(
        args.database_url or fresh_database("givenness_erasure_bench"),
        args.participants,
        args.events,
    )
    written = time.perf_counter() - started
    from django.contrib.auth.models import User
    from django.db import connection
    from django.test import Client

    from studies.models import Study
    from survey.models import Event, Participant
    from survey.services.erasure import participants_erase

    study = Study.objects.get(slug="ofai-tube")
    researcher = User.objects.create_superuser("bench-researcher", password="bench-pw-0123")
    client = Client(HTTP_HOST="127.0.0.1")
    client.force_login(researcher)
    url = f"/survey/{study.slug}/data-rights/erase/"
    # A worker's first request builds the routes' index and compiles the templates: not timed.
    warnings.filterwarnings("ignore", message="No directory at")
    assert client.get(f"/survey/{study.slug}/data-rights/").status_code == 200
    service, page = [], []
    step = max(1, args.participants // (2 * args.erasures + 1))
    for n in range(2 * args.erasures):
        worker_id = f"BENCHPID{(n + 1) * step:08d}"
        before = Participant.objects.filter(study=study).count()
        t0 = time.perf_counter()
        if n % 2 == 0:
            participants_erase(study=study, platform_id=worker_id, user=researcher)
            service.append(1000 * (time.perf_counter() - t0))
        else:
            response = client.post(url, {"platform_id": worker_id, "confirm": "on"})
            page.append(1000 * (time.perf_counter() - t0))
            assert response.status_code == 302, response.status_code
        assert not Participant.objects.filter(worker_id=worker_id).exists()
        assert Participant.objects.filter(study=study).count() == before - 1
    print(
        f"{connection.vendor}, {os.cpu_count()} CPUs, load average "
        f"{' '.join(f'{x:.1f}' for x in os.getloadavg())}; "
        f"{Participant.objects.filter(study=study).count()} participants left, "
        f"{Event.objects.count()} events; crowd written in {written:.1f} s"
    )
    print("| erasure of one participant | median ms | max ms | n |")
    print("| --- | ---: | ---: | ---: |")
    for name, ms in (("service (participants_erase)", service), ("erase page, POST", page)):
        print(f"| {name} | {statistics.median(ms):.1f} | {max(ms):.1f} | {len(ms)} |")


if __name__ == "__main__":
    main()
