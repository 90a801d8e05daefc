"""The project's cache: a table of the database every app process shares, through the ORM."""

import base64
import pickle
import random
from datetime import UTC, datetime

from django.core.cache.backends.base import DEFAULT_TIMEOUT, BaseCache
from django.db import IntegrityError, transaction
from django.utils.timezone import now

from core.models import CacheEntry

# How often a write checks whether the table holds more than MAX_ENTRIES; Django's own database
# cache counts the table at every write.
CULL_CHECK_CHANCE = 0.01


class ModelCache(BaseCache):
    """A cache whose entries are CacheEntry rows; a write is one INSERT ... ON CONFLICT UPDATE.

    The throttles read and write their history at every API call: Django's database cache
    counts the table, reads the key and then updates or inserts it in a transaction at every
    write; this reads in one SELECT and writes in one upsert (bulk_create's, inside its own
    BEGIN/COMMIT), through the ORM's public API only. benchmarks/cache_bench.py measures it
    against both Django's and the backend before it, which overrode DatabaseCache.set.
    """

    def __init__(self, location: str, params: dict):
        super().__init__(params)
        # The settings' documented OPTIONS, read here rather than from BaseCache's private copies.
        options = params.get("OPTIONS", {})
        self.max_entries = int(options.get("MAX_ENTRIES", 300))
        self.cull_frequency = int(options.get("CULL_FREQUENCY", 3))

    def validate_key(self, key: str) -> None:
        """Refuse a key longer than its column before any statement is sent."""
        limit = CacheEntry._meta.get_field("key").max_length
        if len(key) > limit:
            raise ValueError(f"A cache key has at most {limit} characters, not {len(key)}.")
        super().validate_key(key)

    @staticmethod
    def _dumps(value) -> str:
        return base64.b64encode(pickle.dumps(value, pickle.HIGHEST_PROTOCOL)).decode("latin1")

    @staticmethod
    def _loads(text: str):
        return pickle.loads(base64.b64decode(text.encode("latin1")))

    def _expires(self, timeout) -> datetime:
        timeout = self.get_backend_timeout(timeout)
        expires = datetime.max if timeout is None else datetime.fromtimestamp(timeout, tz=UTC)
        return expires.replace(microsecond=0, tzinfo=UTC)

    def _live(self):
        return CacheEntry.objects.filter(expires__gt=now())

    def get(self, key, default=None, version=None):
        key = self.make_and_validate_key(key, version=version)
        value = self._live().filter(key=key).values_list("value", flat=True).first()
        return default if value is None else self._loads(value)

    def get_many(self, keys, version=None):
        made = {self.make_and_validate_key(key, version=version): key for key in keys}
        rows = self._live().filter(key__in=made).values_list("key", "value")
        return {made[key]: self._loads(value) for key, value in rows}

    def set(self, key, value, timeout=DEFAULT_TIMEOUT, version=None):
        key = self.make_and_validate_key(key, version=version)
        entry = CacheEntry(key=key, value=self._dumps(value), expires=self._expires(timeout))
        CacheEntry.objects.bulk_create(
            [entry],
            update_conflicts=True,
            unique_fields=["key"],
            update_fields=["value", "expires"],
        )
        if random.random() < CULL_CHECK_CHANCE:
            self._cull()

    def add(self, key, value, timeout=DEFAULT_TIMEOUT, version=None):
        key = self.make_and_validate_key(key, version=version)
        entry = CacheEntry(key=key, value=self._dumps(value), expires=self._expires(timeout))
        with transaction.atomic():
            CacheEntry.objects.filter(key=key, expires__lte=now()).delete()
            try:
                with transaction.atomic():
                    entry.save(force_insert=True)
            except IntegrityError:
                return False
        return True

    def touch(self, key, timeout=DEFAULT_TIMEOUT, version=None):
        key = self.make_and_validate_key(key, version=version)
        return bool(self._live().filter(key=key).update(expires=self._expires(timeout)))

    def delete(self, key, version=None):
        key = self.make_and_validate_key(key, version=version)
        return bool(CacheEntry.objects.filter(key=key).delete()[0])

    def has_key(self, key, version=None):
        key = self.make_and_validate_key(key, version=version)
        return self._live().filter(key=key).exists()

    def clear(self):
        CacheEntry.objects.all().delete()

    def _cull(self) -> None:
        """Delete expired entries, then the oldest-expiring third if the table is still full."""
        CacheEntry.objects.filter(expires__lte=now()).delete()
        if self.cull_frequency and CacheEntry.objects.count() > self.max_entries:
            oldest = CacheEntry.objects.order_by("expires").values_list("key", flat=True)
            doomed = list(oldest[: max(1, self.max_entries // self.cull_frequency)])
            CacheEntry.objects.filter(key__in=doomed).delete()
