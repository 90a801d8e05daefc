"""Store on each run the annotators' agreement; earlier runs have none recorded."""

from django.db import migrations, models


class Migration(migrations.Migration):
    dependencies = [
        ("modeling", "0002_run_object_slugs"),
    ]

    operations = [
        migrations.AddField(
            model_name="modelrun",
            name="agreement",
            field=models.JSONField(
                blank=True,
                help_text="The annotators' agreement on linguistic statuses when the run was made (Fleiss' and pairwise Cohen's kappa); empty with fewer than two annotators.",
                null=True,
            ),
        ),
    ]
