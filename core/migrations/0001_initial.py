"""CacheEntry, moved from studies: its table (studies_cacheentry) stays, only the state moves."""

from django.db import migrations, models


class Migration(migrations.Migration):
    initial = True

    dependencies = [
        # The table is made there, on a new database as on one migrated before core existed.
        ("studies", "0012_cache_entry"),
    ]

    operations = [
        migrations.SeparateDatabaseAndState(
            state_operations=[
                migrations.CreateModel(
                    name="CacheEntry",
                    fields=[
                        (
                            "key",
                            models.CharField(max_length=255, primary_key=True, serialize=False),
                        ),
                        ("value", models.TextField(help_text="The pickled value, base64-encoded.")),
                        ("expires", models.DateTimeField(db_index=True)),
                    ],
                    options={
                        "db_table": "studies_cacheentry",
                        "verbose_name_plural": "cache entries",
                    },
                ),
            ],
            database_operations=[],
        ),
    ]
