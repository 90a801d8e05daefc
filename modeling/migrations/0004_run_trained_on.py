"""Record on each run its ML smoothing, what it was trained on and its protocol version."""

from django.db import migrations, models


class Migration(migrations.Migration):
    dependencies = [
        ("modeling", "0003_run_agreement"),
    ]

    operations = [
        migrations.RemoveConstraint(
            model_name="modelrun",
            name="model_run_unique_data_and_parameters",
        ),
        migrations.AddField(
            model_name="modelrun",
            name="ml_alpha",
            field=models.FloatField(
                default=0.0, help_text="Dirichlet smoothing of the maximum-likelihood CSF (csf_ml)."
            ),
        ),
        migrations.AddField(
            model_name="modelrun",
            name="protocol",
            field=models.PositiveSmallIntegerField(
                default=1, help_text="Version of the evaluation protocol the run was computed with."
            ),
        ),
        migrations.AddField(
            model_name="modelrun",
            name="train_fingerprint",
            field=models.CharField(
                blank=True,
                help_text="sha256 of the training studies' fingerprints in order; empty for this study.",
                max_length=64,
            ),
        ),
        migrations.AddField(
            model_name="modelrun",
            name="train_on",
            field=models.CharField(
                choices=[
                    ("this", "This study (leave-one-out, the paper's protocol)"),
                    ("other", "Other studies (trained there, tested on this study)"),
                    ("both", "Both: other studies' models beside this study's leave-one-out ones"),
                ],
                default="this",
                max_length=5,
            ),
        ),
        migrations.AddField(
            model_name="modelrun",
            name="trained_on",
            field=models.JSONField(
                blank=True,
                default=list,
                help_text="The other studies the run was trained on, in order: slug, title, fingerprint and the sha256 of each of their two engine CSVs; empty when trained on this study only.",
            ),
        ),
        migrations.AddConstraint(
            model_name="modelrun",
            constraint=models.UniqueConstraint(
                fields=(
                    "study",
                    "fingerprint",
                    "alpha",
                    "fsm",
                    "q1_only",
                    "seed",
                    "source",
                    "bootstrap",
                    "ml_alpha",
                    "train_on",
                    "train_fingerprint",
                    "protocol",
                ),
                name="model_run_unique_data_and_parameters",
            ),
        ),
        migrations.AddConstraint(
            model_name="modelrun",
            constraint=models.CheckConstraint(
                condition=models.Q(("ml_alpha__gte", 0)), name="model_run_ml_alpha_not_negative"
            ),
        ),
        migrations.AddConstraint(
            model_name="modelrun",
            constraint=models.CheckConstraint(
                condition=models.Q(
                    models.Q(("train_fingerprint", ""), ("train_on", "this")),
                    models.Q(
                        ("train_on__in", ["other", "both"]),
                        models.Q(("train_fingerprint", ""), _negated=True),
                    ),
                    _connector="OR",
                ),
                name="model_run_trained_elsewhere_has_fingerprint",
            ),
        ),
    ]
