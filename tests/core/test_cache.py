"""The project's cache: a model's table, one statement per write, made by migrate."""

import os
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest
from django.core.cache import cache
from django.db import connection

from core import cache as project_cache
from core.models import CacheEntry

pytestmark = pytest.mark.django_db

ROOT = Path(__file__).resolve().parents[2]
TABLE = CacheEntry._meta.db_table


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
    small = project_cache.ModelCache("", {"OPTIONS": {"MAX_ENTRIES": 10}})
    for k in range(30):
        small.set(f"k{k}", k, 60)
    assert CacheEntry.objects.count() <= 11
    # The newest entries stay: the oldest-expiring go first.
    assert small.get("k29") == 29


def test_a_full_table_loses_its_expired_entries_first(monkeypatch):
    monkeypatch.setattr(project_cache, "CULL_CHECK_CHANCE", 1.0)
    small = project_cache.ModelCache("", {"OPTIONS": {"MAX_ENTRIES": 10}})
    for k in range(5):
        small.set(f"old{k}", k, -1)
    small.set("kept", "yes", 60)
    assert list(CacheEntry.objects.values_list("key", flat=True)) == [":1:kept"]


def test_add_touch_delete_has_key_get_many_and_clear():
    assert cache.add("a", 1, 60) is True
    assert cache.add("a", 2, 60) is False
    assert cache.get("a") == 1
    cache.set("gone", 1, -1)
    assert cache.add("gone", "again", 60) is True and cache.get("gone") == "again"
    assert cache.has_key("a") and not cache.has_key("missing")
    assert cache.touch("a", None) is True and cache.touch("missing", 60) is False
    cache.set_many({"b": [2], "c": {"x": 3}}, 60)
    assert cache.get_many(["a", "b", "c", "missing"]) == {"a": 1, "b": [2], "c": {"x": 3}}
    assert cache.delete("b") is True and cache.delete("b") is False
    assert cache.incr("a") == 2
    cache.clear()
    assert not CacheEntry.objects.exists()


def test_a_key_longer_than_the_column_is_refused_before_writing():
    with pytest.raises(ValueError, match="255"):
        cache.set("k" * 300, 1, 60)
    assert not CacheEntry.objects.exists()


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
