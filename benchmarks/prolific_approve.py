"""Benchmark approving 1,000 Prolific completes (and paying their bonuses) against the fake server.

Migrates a fresh database (PostgreSQL when BENCH_POSTGRES's server answers, else SQLite), makes
a study of 100 cells x 10 (25 monologues of 4 utterances), creates and publishes its Prolific
study on survey.prolific.fake's server on 127.0.0.1, lets 1,000 participants complete it in the
app and on Prolific, then times the review task from the queue to its end, run by the project's
worker (modeling.worker, batch mode): reading the submissions page by page, approving them,
setting up and paying a bonus each, and finding no place to add. By default Prolific answers one
429 (Retry-After: 1) and one 503 on the way, which the client waits out.

    .venv/bin/python benchmarks/prolific_approve.py [--completes 1000] [--no-failures]
"""

import argparse
import os
import secrets
import sys
import tempfile
import time
from decimal import Decimal
from pathlib import Path

sys.path[:0] = [str(Path(__file__).resolve().parent), str(Path(__file__).resolve().parents[1])]

from import_bench import drop_database  # noqa: E402
from modeling_server import environment  # noqa: E402
from serving import fresh_database  # noqa: E402

TARGET = 10
UTTERANCES = 4


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--completes", type=int, default=1000)
    parser.add_argument("--no-failures", action="store_true", help="no 429 or 503 on the way")
    args = parser.parse_args()
    monologues = max(1, args.completes // (TARGET * UTTERANCES))

    url = fresh_database("givenness_bench_prolific")
    from cryptography.fernet import Fernet

    os.environ.update(environment(url, tempfile.mkdtemp(prefix="givenness-bench-")))
    os.environ["PROLIFIC_TOKEN_KEY"] = Fernet.generate_key().decode()
    import django

    django.setup()
    from django.core.management import call_command
    from django.utils import timezone

    call_command("migrate", verbosity=0)

    from modeling.worker import Worker
    from studies.models import Monologue, Study, Utterance
    from survey.models import Participant, State, SurveySettings
    from survey.prolific.client import ProlificClient
    from survey.prolific.fake import fake_prolific_serving
    from survey.prolific.models import ProlificLink, ProlificTask
    from survey.prolific.recruiting import study_create, study_publish
    from survey.prolific.selectors import cells_shortfall
    from survey.prolific.setup import prolific_setup_update, prolific_token_store
    from survey.prolific.tasks import prolific_task_queue
    from survey.services.cells import cells_sync

    study = Study.objects.create(slug="prolific-bench", title="Prolific bench", status=Study.LIVE)
    for m in range(monologues):
        monologue = Monologue.objects.create(study=study, slug=f"m{m}", title=f"M{m}", order=m + 1)
        for u in range(UTTERANCES):
            Utterance.objects.create(monologue=monologue, order=u + 1, text="Look at it.")
    SurveySettings.objects.create(
        study=study,
        target_per_cell=TARGET,
        prolific_code_valid="C0VALID",
        prolific_code_excluded="C0EXCL",
        prolific_code_technical="C0TECH",
    )
    cells = cells_sync(study=study)

    with fake_prolific_serving() as (fake, api):
        from django.conf import settings

        settings.PROLIFIC_API_URL = api
        prolific_token_store(study=study, token=fake.token, user=None)
        prolific_setup_update(
            study=study,
            user=None,
            name="Bench",
            description="Bench study.",
            reward=Decimal("1.50"),
            bonus=Decimal("0.10"),
            estimated_minutes=10,
            excluded_action="approve",
            technical_action="return",
        )
        link = ProlificLink.objects.get(study=study)
        client = ProlificClient(token=fake.token)
        study_create(link=link, client=client, study_url="https://example.org/s/prolific-bench/")
        study_publish(link=link, client=client)
        now = timezone.now()
        people = []
        for index in range(len(cells) * TARGET):
            pid = secrets.token_hex(12)
            submission = fake.join(link.prolific_study_id, pid)
            fake.submit(submission["id"], "C0VALID")
            people.append(
                Participant(
                    study=study,
                    token=secrets.token_urlsafe(32)[:43],
                    platform=Participant.Platform.PROLIFIC,
                    worker_id=pid,
                    platform_session_id=submission["id"],
                    cell=cells[index % len(cells)],
                    state=State.COMPLETED,
                    attention_passed=True,
                    completion_code=secrets.token_hex(8),
                    completed_at=now,
                    consent_at=now,
                    prolific_code="C0VALID",
                )
            )
        Participant.objects.bulk_create(people, batch_size=500)
        if not args.no_failures:
            fake.fail(429, retry_after="1", path="/submissions/")
            fake.fail(503, path="bulk-approve")
        calls_before = len(fake.calls)

        started = time.perf_counter()
        task = prolific_task_queue(study=study, kind="review", user=None)
        Worker(
            queue_names=["default"],
            interval=0,
            batch=True,
            backend_name="default",
            startup_delay=False,
            max_tasks=None,
            worker_id="bench",
            excluded_queue_names=[],
        ).run()
        elapsed = time.perf_counter() - started

        task = ProlificTask.objects.get(pk=task.pk)
        approved = len(fake.of_study(link.prolific_study_id, "APPROVED"))
        print(f"database: {url.split('://')[0]}; cells: {len(cells)} x {TARGET}")
        print(f"review task: {task.status} {task.error}".strip())
        print(
            f"approved on Prolific: {approved}; approved twice: {sum(n > 1 for n in fake.approvals.values())}"
        )
        print(
            f"bonuses paid: {len(fake.paid_bonuses())}; places: {fake.studies[link.prolific_study_id]['total_available_places']}"
        )
        print(f"calls to Prolific: {len(fake.calls) - calls_before}")
        print(f"queue to finished: {elapsed:.2f} s (target < 60 s)")
        print(f"valid completes still lacking: {cells_shortfall(study=study)[0]}")
    from django.db import connections

    connections.close_all()
    drop_database(url)


if __name__ == "__main__":
    main()
