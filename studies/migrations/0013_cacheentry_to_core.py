"""CacheEntry moved to core: studies forgets the model, its table stays for core's."""

from django.db import migrations


class Migration(migrations.Migration):
    dependencies = [
        ("studies", "0012_cache_entry"),
        ("core", "0001_initial"),
    ]

    operations = [
        migrations.SeparateDatabaseAndState(
            state_operations=[migrations.DeleteModel(name="CacheEntry")],
            database_operations=[],
        ),
    ]
