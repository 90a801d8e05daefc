"""The project's cache: the database's, one statement per write, created by migrate."""

import os
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest
from django.core.cache import cache
from django.db import connection

from studies import cache as project_cache

pytestmark = pytest.mark.django_db

ROOT = Path(__file__).resolve().parents[2]
TABLE = "givenness_cache"


def test_a_value_is_written_read_and_replaced(django_assert_num_queries):
    with django_assert_num_queries(1):
        cache.set("history", [3.0, 2.0], 60)
    cache.set("history", [4.0, 3.0, 2.0], 60)
    assert cache.get("history") == [4.0, 3.0, 2.0]
    cache.set("forever", {"a": 1}, None)
    assert cache.get("forever") == {"a": 1}


def test_an_expired_value_is_gone():
    cache.set("short", 1, -1)
    assert cache.get("short", "gone") == "gone"


def test_a_full_table_is_culled(monkeypatch):
    monkeypatch.setattr(project_cache, "CULL_CHECK_CHANCE", 1.0)
    small = project_cache.UpsertDatabaseCache(TABLE, {"OPTIONS": {"MAX_ENTRIES": 10}})
    for k in range(30):
        small.set(f"k{k}", k, 60)
    with connection.cursor() as cursor:
        cursor.execute(f"SELECT COUNT(*) FROM {TABLE}")
        assert cursor.fetchone()[0] <= 11


def test_migrate_creates_the_table(tmp_path):
    database = tmp_path / "fresh.sqlite3"
    environment = {**os.environ, "DEBUG": "1", "DATABASE_URL": f"sqlite:///{database}"}
    result = subprocess.run(
        [sys.executable, "manage.py", "migrate", "--noinput", "-v", "0"],
        cwd=ROOT,
        env=environment,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    with sqlite3.connect(database) as fresh:
        tables = {row[0] for row in fresh.execute("SELECT name FROM sqlite_master")}
    assert TABLE in tables


@pytest.mark.postgres
@pytest.mark.skipif(connection.vendor != "postgresql", reason="needs PostgreSQL")
def test_on_postgresql_the_table_is_unlogged():
    with connection.cursor() as cursor:
        cursor.execute("SELECT relpersistence FROM pg_class WHERE relname = %s", [TABLE])
        assert cursor.fetchone() == ("u",)
