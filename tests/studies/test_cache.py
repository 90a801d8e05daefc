"""The project's cache: the database's, one statement per write, created by migrate."""

import pytest
from django.core.cache import cache
from django.core.management import call_command
from django.db import connection

from studies import cache as project_cache

pytestmark = pytest.mark.django_db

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
    monkeypatch.setattr(cache, "_max_entries", 10)
    for k in range(30):
        cache.set(f"k{k}", k, 60)
    with connection.cursor() as cursor:
        cursor.execute(f"SELECT COUNT(*) FROM {TABLE}")
        assert cursor.fetchone()[0] <= 11


def test_migrate_creates_the_table():
    with connection.cursor() as cursor:
        cursor.execute(f"DROP TABLE {TABLE}")
    assert TABLE not in connection.introspection.table_names()
    call_command("migrate", verbosity=0)
    assert TABLE in connection.introspection.table_names()
    cache.set("back", True, 60)
    assert cache.get("back") is True


@pytest.mark.postgres
@pytest.mark.skipif(connection.vendor != "postgresql", reason="needs PostgreSQL")
def test_on_postgresql_the_table_is_unlogged():
    with connection.cursor() as cursor:
        cursor.execute("SELECT relpersistence FROM pg_class WHERE relname = %s", [TABLE])
        assert cursor.fetchone() == ("u",)
