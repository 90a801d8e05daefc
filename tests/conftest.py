"""Fixtures shared by the whole suite."""

import fcntl
import json
import os
from pathlib import Path

import pytest
from django.core.management import call_command

from studies.management.commands.seed_demo import DEMO_BUNDLE, DEMO_SLUG

# A test whose fixtures include none of these cannot reach a database: pytest-django refuses it.
DATABASE_FIXTURES = frozenset(
    {
        "db",
        "transactional_db",
        "django_db_reset_sequences",
        "django_db_serialized_rollback",
        "_django_db_helper",
        "live_server",
    }
)


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    """Mark the tests that touch no database ``nodb``: CI runs them once, not per database."""
    for item in items:
        uses_database = item.get_closest_marker("django_db") is not None or any(
            name in DATABASE_FIXTURES for name in getattr(item, "fixturenames", ())
        )
        if not uses_database:
            item.add_marker(pytest.mark.nodb)


@pytest.fixture(autouse=True)
def _media_root(settings, tmp_path_factory):
    """Keep every test's uploaded and imported files out of the project folder."""
    settings.MEDIA_ROOT = tmp_path_factory.mktemp("media")


@pytest.fixture(autouse=True)
def _fast_password_hashing(settings):
    """Hash passwords cheaply: the suite creates hundreds of accounts, none of them real."""
    settings.PASSWORD_HASHERS = ["django.contrib.auth.hashers.MD5PasswordHasher"]


IMMEDIATE_TASKS = {"default": {"BACKEND": "django_tasks.backends.immediate.ImmediateBackend"}}


@pytest.fixture(autouse=True)
def _immediate_tasks(settings):
    """Run background tasks where they are enqueued: a test sees a queued run computed at once.

    The tests of the queue itself, and the browser tests of a worker, ask for the database
    backend with the ``database_tasks`` fixture.
    """
    settings.TASKS = IMMEDIATE_TASKS


@pytest.fixture
def database_tasks(settings, monkeypatch):
    """Queue background tasks in the database, for a worker (tests/worker.py) to run."""
    from django_tasks_db.management.commands import db_worker

    settings.TASKS = {"default": {"BACKEND": "django_tasks_db.DatabaseBackend"}}
    # A real worker recycles its connection between tasks; in a test the connection holds the
    # test's own transaction, which closing it would end.
    monkeypatch.setattr(db_worker, "close_old_connections", lambda: None)


@pytest.fixture
def fake_prolific(settings):
    """Serve a fake Prolific on 127.0.0.1 for the test; the app's API URL points at it."""
    from survey.prolific.fake import fake_prolific_serving

    with fake_prolific_serving() as (fake, url):
        settings.PROLIFIC_API_URL = url
        yield fake


@pytest.fixture(autouse=True)
def _no_random_cache_cull(monkeypatch):
    """Never check the cache's size at random: counted-query tests would fail one write in 100."""
    from core import cache

    monkeypatch.setattr(cache, "CULL_CHECK_CHANCE", 0.0)


_ALIGNMENTS: dict = {}


@pytest.fixture(autouse=True)
def _memoised_alignments(monkeypatch):
    """Decode each distinct (recording, words, lexicon, beams) once per test process.

    The aligner is a pure function of them, and the demo's four recordings are aligned again by
    every test that imports the demo (a second of pocketsphinx each time); a memoised alignment
    reports the progress its first one did. tests/studies/test_alignment*.py test the aligner.
    """
    import hashlib

    from studies import aligner

    real = aligner.align

    def align(samples, words, *, lexicon=None, beams=aligner.BEAMS, progress=None):
        key = (
            hashlib.sha256(samples.tobytes()).hexdigest(),
            samples.dtype.str,
            tuple(words),
            tuple(sorted((lexicon or {}).items())),
            tuple(beams),
        )
        return _memoised(
            _ALIGNMENTS,
            key,
            lambda record: real(samples, words, lexicon=lexicon, beams=beams, progress=record),
            progress,
        )

    monkeypatch.setattr(aligner, "align", align)


def _memoised(memo: dict, key, compute, progress):
    """Return a copy of compute(record)'s result, computed once per key; replay its progress.

    compute reports its progress to record, which passes it on the first time and keeps it, so
    that every later call with the same key reports the same steps.
    """
    import copy

    if key not in memo:
        reported = []

        def record(*step):
            reported.append(step)
            if progress is not None:
                progress(*step)

        memo[key] = (compute(record), reported)
        return copy.deepcopy(memo[key][0])
    result, reported = memo[key]
    if progress is not None:
        for step in reported:
            progress(*step)
    return copy.deepcopy(result)


_EVALUATIONS: dict = {}


def _evaluation_key(linguistic, responses, train, options):
    """Key an evaluation by what it computes from: its tables, training sets and options.

    The progress callback is left out: each run passes a fresh one, and it only reports.
    """
    import pandas as pd

    forms, cues = options.get("forms"), options.get("cues")
    return (
        pd.util.hash_pandas_object(linguistic).sum(),
        pd.util.hash_pandas_object(responses.astype(str)).sum(),
        None if forms is None else pd.util.hash_pandas_object(forms).sum(),
        None if cues is None else pd.util.hash_pandas_object(cues).sum(),
        tuple(t.fingerprint for t in train),
        tuple(sorted((k, v) for k, v in options.items() if k not in ("progress", "forms", "cues"))),
    )


def _memoise_evaluations(monkeypatch):
    """Compute each distinct evaluation of the demo once per test session.

    The engine is a pure function of its two tables, their training sets and its options, and
    the demo's runs are the same in every test that seeds it; the engine's own results are tested
    by tests/modeling/engine/. A memoised evaluation reports the progress its first one did.
    """

    from modeling.services import runs

    real = runs.evaluate

    def evaluate(linguistic, responses, *, train=(), progress=None, **options):
        return _memoised(
            _EVALUATIONS,
            _evaluation_key(linguistic, responses, train, options),
            lambda record: real(linguistic, responses, train=train, progress=record, **options),
            progress,
        )

    monkeypatch.setattr(runs, "evaluate", evaluate)


@pytest.fixture
def _memoised_evaluations(monkeypatch):
    """Take the demo's evaluations from the session's memo (see _memoise_evaluations)."""
    _memoise_evaluations(monkeypatch)


@pytest.fixture
def demo_study(db, _demo_study_dump):
    """Return the demo study ofai-tube as its bundle imports it (no other app's demo data).

    The bundle is imported once per run (_demo_study_dump, shared by the run's test processes);
    each test loads its rows and saves its files through the test's own storage.
    """
    from studies.models import Study

    study = Study.objects.filter(slug=DEMO_SLUG).first()
    if study is None:
        _load(_demo_study_dump)
        study = Study.objects.get(slug=DEMO_SLUG)
    return study


# Rows that migrations and their post_migrate signals make in every test database (a flush
# makes them again, under new keys), and rows of a request: never part of the seeded demo.
# The cache (drawn figures) is not demo data: each test starts with it empty, as before.
_NOT_DEMO_DATA = (
    "contenttypes",
    "auth.permission",
    "auth.group",
    "sessions",
    "admin.logentry",
    "core.cacheentry",
)


# Where the dumps are kept: GIVENNESS_TEST_DUMPS (.ci/run gives its steps one fresh folder, so
# that the PostgreSQL, browser and SQLite runs share them), else the folder the test processes
# of one run share (pytest-xdist's workers' common base folder).
DUMPS_ENV = "GIVENNESS_TEST_DUMPS"


def _dumps_folder(tmp_path_factory) -> Path:
    shared = os.environ.get(DUMPS_ENV)
    if shared:
        return Path(shared)
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def _dump_of(make, name, tmp_path_factory, django_db_blocker, *, debug: bool):
    """Return the rows and media folder of make(), made once for every process that shares them.

    The first process to ask runs make() in a transaction that is rolled back and dumps every
    table but _NOT_DEMO_DATA (a fixture file) with the files make() saved and each table's
    largest key; the others wait for it (a lock file) and read the same files. make() runs with
    the settings the suite's autouse fixtures give every test (and DEBUG as given), so that
    loading the dump in a test (_load) gives what make() would have made there. Every process
    then moves its database's key counters past the dump's keys, so that a row a test writes
    before loading the dump gets a key of its own instead of being overwritten by it.
    """
    from django.apps import apps
    from django.conf import settings
    from django.db import transaction
    from django.db.models import AutoField, Max
    from django.test import override_settings

    from core import cache

    folder = _dumps_folder(tmp_path_factory) / name
    rows, media, tops_file = folder / "rows.json", folder / "media", folder / "tops.json"
    folder.parent.mkdir(parents=True, exist_ok=True)
    with (
        open(folder.parent / f"{name}.lock", "w") as lock,
        django_db_blocker.unblock(),
    ):
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not tops_file.exists():
            folder.mkdir(exist_ok=True)
            filesystem = {"BACKEND": "django.core.files.storage.FileSystemStorage"}
            with (
                pytest.MonkeyPatch.context() as monkeypatch,
                override_settings(
                    DEBUG=debug,
                    MEDIA_ROOT=media,
                    STORAGES={**settings.STORAGES, "default": filesystem},
                    TASKS=IMMEDIATE_TASKS,
                    PASSWORD_HASHERS=["django.contrib.auth.hashers.MD5PasswordHasher"],
                ),
                transaction.atomic(),
            ):
                monkeypatch.setattr(cache, "CULL_CHECK_CHANCE", 0.0)
                _memoise_evaluations(monkeypatch)
                make()
                call_command(
                    "dumpdata",
                    exclude=list(_NOT_DEMO_DATA),
                    natural_foreign=True,
                    use_base_manager=True,
                    output=str(rows),
                    verbosity=0,
                )
                tops = [
                    [model._meta.db_table, model._meta.pk.column, top]
                    for model in apps.get_models()
                    if isinstance(model._meta.pk, AutoField)
                    and (top := model._base_manager.aggregate(top=Max("pk"))["top"])
                ]
                transaction.set_rollback(True)
            # Written last: its presence says the dump is whole.
            tops_file.write_text(json.dumps(tops))
        _keys_past(json.loads(tops_file.read_text()))
    return rows, media


def _keys_past(tops: list[list]) -> None:
    """Move each table's key counter past the key in tops ([table, key column, key]), never back."""
    from django.db import connection, transaction

    with transaction.atomic(), connection.cursor() as cursor:
        for table, column, top in tops:
            if connection.vendor == "postgresql":
                cursor.execute(
                    "SELECT setval(s, GREATEST(%s, nextval(s))) "
                    "FROM pg_get_serial_sequence(%s, %s) AS s",
                    [top, table, column],
                )
            else:
                cursor.execute("SELECT seq FROM sqlite_sequence WHERE name = %s", [table])
                kept = cursor.fetchone()
                cursor.execute("DELETE FROM sqlite_sequence WHERE name = %s", [table])
                cursor.execute(
                    "INSERT INTO sqlite_sequence (name, seq) VALUES (%s, %s)",
                    [table, max(top, kept[0] if kept else 0)],
                )


def _load(dump) -> None:
    """Load a dump's rows (_dump_of) and save its files through the test's own storage."""
    from django.core.files import File
    from django.core.files.storage import default_storage

    rows, media = dump
    call_command("loaddata", str(rows), verbosity=0)
    for path in sorted(p for p in media.rglob("*") if p.is_file()):
        name = path.relative_to(media).as_posix()
        with path.open("rb") as content:
            saved = default_storage.save(name, File(content))
        assert saved == name, f"the demo's file {name} was saved as {saved}"


@pytest.fixture(scope="session")
def _demo_study_dump(django_db_setup, django_db_blocker, tmp_path_factory):
    """Import the demo study's bundle once per run and return its rows and media folder."""
    from studies.bundles import study_import
    from studies.models import Study

    def make():
        study_import(directory=DEMO_BUNDLE, status=Study.LIVE)

    return _dump_of(make, "demo_study", tmp_path_factory, django_db_blocker, debug=False)


@pytest.fixture(scope="session")
def _seeded_demo_dump(django_db_setup, django_db_blocker, tmp_path_factory):
    """Run seed_demo once per run and return its rows (a fixture file) and its media folder."""

    def make():
        call_command("seed_demo", stdout=open("/dev/null", "w"))  # noqa: SIM115

    return _dump_of(make, "seeded_demo", tmp_path_factory, django_db_blocker, debug=True)


@pytest.fixture
def seeded_demo(request, db, settings, _seeded_demo_dump, _memoised_evaluations):
    """Load what seed_demo makes with DEBUG on: the demo study, every app's demo data, the accounts.

    seed_demo runs once per run (_seeded_demo_dump); each test loads its rows and saves its
    files through the test's own storage. The demo researcher owns the demo studies; a test's
    `researcher`, if it has one, is a collaborator on them, as if the owner had added them on the
    people page.
    """
    from studies.memberships import COLLABORATOR, membership_add
    from studies.models import Study

    settings.DEBUG = True
    _load(_seeded_demo_dump)
    if "researcher" in request.fixturenames:
        researcher = request.getfixturevalue("researcher")
        for study in Study.objects.filter(memberships__role="owner"):
            membership_add(study=study, username=researcher.username, role=COLLABORATOR)
    return Study.objects.get(slug=DEMO_SLUG)


@pytest.fixture
def researcher(db):
    from tests.factories import ResearcherFactory

    return ResearcherFactory()


@pytest.fixture
def rclient(researcher):
    """Return a test client signed in as the researcher."""
    from django.test import Client

    client = Client()
    client.force_login(researcher)
    return client


@pytest.fixture
def annotator(db):
    from tests.factories import AnnotatorFactory

    return AnnotatorFactory()


@pytest.fixture
def throttle_clock(monkeypatch):
    """Stop the throttles' clock (a one-item list holding the time, in seconds) to move it by hand."""
    from django.core.cache import cache
    from rest_framework.throttling import SimpleRateThrottle

    class Unexpiring:
        """The project's cache, keeping the throttles' histories however slowly the test runs."""

        def get(self, key, default=None):
            return cache.get(key, default)

        def set(self, key, value, timeout=None):
            # A history drops its old entries by the stopped clock; the cache's own expiry
            # would drop all of it by the real one.
            cache.set(key, value, None)

    clock = [1_800_000_000.0]
    monkeypatch.setattr(SimpleRateThrottle, "timer", lambda self: clock[0])
    monkeypatch.setattr(SimpleRateThrottle, "cache", Unexpiring())
    return clock
