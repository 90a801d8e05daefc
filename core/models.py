"""Models of what every app uses: the cache's entries."""

from django.db import models


class CacheEntry(models.Model):
    """One entry of the project's cache (core.cache): throttle histories and report figures."""

    key = models.CharField(max_length=255, primary_key=True)
    value = models.TextField(help_text="The pickled value, base64-encoded.")
    expires = models.DateTimeField(db_index=True)

    class Meta:
        # The table it had in studies, whose model it was before core existed.
        db_table = "studies_cacheentry"
        verbose_name_plural = "cache entries"

    def __str__(self) -> str:
        return self.key
