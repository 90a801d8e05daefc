"""The project's cache: Django's database cache, written in one statement, in a table of its own."""

import base64
import pickle
import random
from datetime import UTC, datetime

from django.conf import settings
from django.core.cache.backends.base import DEFAULT_TIMEOUT
from django.core.cache.backends.db import DatabaseCache
from django.core.management import call_command
from django.db import connections, router
from django.utils.timezone import now

# How often a write checks whether the table holds more than MAX_ENTRIES; Django's own backend
# counts the table at every write.
CULL_CHECK_CHANCE = 0.01


class UpsertDatabaseCache(DatabaseCache):
    """Django's database cache whose set is one INSERT ... ON CONFLICT, without a transaction."""

    # The throttles write their history at every API call: Django's set counts the table, reads
    # the key and then updates or inserts it in a transaction, four round trips where this is one.
    def set(self, key, value, timeout=DEFAULT_TIMEOUT, version=None):
        key = self.make_and_validate_key(key, version=version)
        timeout = self.get_backend_timeout(timeout)
        db = router.db_for_write(self.cache_model_class)
        connection = connections[db]
        quote = connection.ops.quote_name
        table, column_key, column_value, column_expires = map(
            quote, (self._table, "cache_key", "value", "expires")
        )
        expires = datetime.max if timeout is None else datetime.fromtimestamp(timeout, tz=UTC)
        expires = connection.ops.adapt_datetimefield_value(expires.replace(microsecond=0))
        pickled = base64.b64encode(pickle.dumps(value, self.pickle_protocol)).decode("latin1")
        with connection.cursor() as cursor:
            cursor.execute(
                f"INSERT INTO {table} ({column_key}, {column_value}, {column_expires}) "
                f"VALUES (%s, %s, %s) ON CONFLICT ({column_key}) DO UPDATE "
                f"SET {column_value} = EXCLUDED.{column_value}, "
                f"{column_expires} = EXCLUDED.{column_expires}",
                [key, pickled, expires],
            )
            if random.random() < CULL_CHECK_CHANCE:
                cursor.execute(f"SELECT COUNT(*) FROM {table}")
                count = cursor.fetchone()[0]
                if count > self._max_entries:
                    self._cull(db, cursor, now().replace(microsecond=0), count)


def cache_table_create(using: str = "default", **kwargs) -> None:
    """Create the database cache's tables (settings.CACHES) if missing; unlogged on PostgreSQL."""
    call_command("createcachetable", database=using, verbosity=0)
    connection = connections[using]
    if connection.vendor != "postgresql":
        return
    tables = [
        cache["LOCATION"]
        for cache in settings.CACHES.values()
        if "DatabaseCache" in cache["BACKEND"]
    ]
    with connection.cursor() as cursor:
        cursor.execute(
            "SELECT relname FROM pg_class WHERE relname = ANY(%s) AND relpersistence = 'p'",
            [tables],
        )
        for (table,) in cursor.fetchall():
            # What the cache holds (throttle histories) may be lost in a crash: an unlogged
            # table spares every write the wait for the write-ahead log to reach the disk.
            cursor.execute(f"ALTER TABLE {connection.ops.quote_name(table)} SET UNLOGGED")
