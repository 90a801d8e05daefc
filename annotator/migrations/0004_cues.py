"""Cue kinds, cue sources and cues, the annotation layers setting; every study gets gaze and gesture."""

import django.db.models.deletion
import django.db.models.functions.text
import django.db.models.lookups
from django.conf import settings
from django.db import migrations, models

# The kinds every study has, in this order; a study may add its own beside them.
DEFAULT_KINDS = (("gaze", "gaze"), ("gesture", "gesture"))


def add_default_kinds(apps, schema_editor):
    """Give every existing study the kinds gaze and gesture."""
    study_model = apps.get_model("studies", "Study")
    kind_model = apps.get_model("annotator", "CueKind")
    kind_model.objects.bulk_create(
        kind_model(study_id=study_id, name=name, counts_as=counts_as, position=position)
        for study_id in study_model.objects.values_list("id", flat=True)
        for position, (name, counts_as) in enumerate(DEFAULT_KINDS)
    )


def remove_default_kinds(apps, schema_editor):
    apps.get_model("annotator", "CueKind").objects.all().delete()


class Migration(migrations.Migration):
    dependencies = [
        ("annotator", "0003_suggestions"),
        ("studies", "0012_cache_entry"),
        migrations.swappable_dependency(settings.AUTH_USER_MODEL),
    ]

    operations = [
        migrations.CreateModel(
            name="Cue",
            fields=[
                (
                    "id",
                    models.BigAutoField(
                        auto_created=True, primary_key=True, serialize=False, verbose_name="ID"
                    ),
                ),
                ("start_seconds", models.FloatField()),
                ("end_seconds", models.FloatField()),
                ("created_at", models.DateTimeField(auto_now_add=True)),
                ("updated_at", models.DateTimeField(auto_now=True)),
            ],
            options={
                "ordering": ["source", "start_seconds", "end_seconds", "id"],
            },
        ),
        migrations.CreateModel(
            name="CueKind",
            fields=[
                (
                    "id",
                    models.BigAutoField(
                        auto_created=True, primary_key=True, serialize=False, verbose_name="ID"
                    ),
                ),
                ("name", models.CharField(max_length=40)),
                (
                    "counts_as",
                    models.CharField(
                        choices=[("gaze", "Gaze"), ("gesture", "Gesture")], max_length=7
                    ),
                ),
                ("position", models.PositiveSmallIntegerField(default=0)),
            ],
            options={
                "ordering": ["study", "position", "id"],
            },
        ),
        migrations.CreateModel(
            name="CueSource",
            fields=[
                (
                    "id",
                    models.BigAutoField(
                        auto_created=True, primary_key=True, serialize=False, verbose_name="ID"
                    ),
                ),
                (
                    "imported_name",
                    models.CharField(
                        blank=True,
                        help_text="The imported file's name (an ELAN or TextGrid file).",
                        max_length=255,
                    ),
                ),
                ("imported_at", models.DateTimeField(blank=True, null=True)),
            ],
            options={
                "ordering": ["monologue", "id"],
            },
        ),
        migrations.AddField(
            model_name="annotationsettings",
            name="cue_annotators",
            field=models.ManyToManyField(
                blank=True, related_name="cue_annotation_settings", to=settings.AUTH_USER_MODEL
            ),
        ),
        migrations.AddField(
            model_name="annotationsettings",
            name="cue_annotators_mode",
            field=models.CharField(
                choices=[
                    ("assigned", "Every annotator of the monologue"),
                    ("chosen", "Only the chosen annotators"),
                ],
                default="assigned",
                max_length=8,
            ),
        ),
        migrations.AddField(
            model_name="annotationsettings",
            name="layers",
            field=models.CharField(
                choices=[
                    ("mentions", "Mentions"),
                    ("cues", "Cues (gaze and gesture on the recording)"),
                    ("both", "Mentions and cues"),
                ],
                default="mentions",
                max_length=8,
            ),
        ),
        migrations.AddField(
            model_name="mentionaction",
            name="layer",
            field=models.CharField(
                choices=[("mention", "Mention"), ("cue", "Cue")], default="mention", max_length=7
            ),
        ),
        migrations.AddConstraint(
            model_name="annotationsettings",
            constraint=models.CheckConstraint(
                condition=models.Q(("layers__in", ["mentions", "cues", "both"])),
                name="annotation_layers_known",
            ),
        ),
        migrations.AddConstraint(
            model_name="annotationsettings",
            constraint=models.CheckConstraint(
                condition=models.Q(("cue_annotators_mode__in", ["assigned", "chosen"])),
                name="cue_annotators_mode_known",
            ),
        ),
        migrations.AddConstraint(
            model_name="mentionaction",
            constraint=models.CheckConstraint(
                condition=models.Q(("layer__in", ["mention", "cue"])),
                name="mention_action_layer_known",
            ),
        ),
        migrations.AddField(
            model_name="cue",
            name="scene_object",
            field=models.ForeignKey(
                on_delete=django.db.models.deletion.CASCADE,
                related_name="cues",
                to="studies.sceneobject",
            ),
        ),
        migrations.AddField(
            model_name="cuekind",
            name="study",
            field=models.ForeignKey(
                on_delete=django.db.models.deletion.CASCADE,
                related_name="cue_kinds",
                to="studies.study",
            ),
        ),
        migrations.AddField(
            model_name="cue",
            name="kind",
            field=models.ForeignKey(
                on_delete=django.db.models.deletion.PROTECT,
                related_name="cues",
                to="annotator.cuekind",
            ),
        ),
        migrations.AddField(
            model_name="cuesource",
            name="annotator",
            field=models.ForeignKey(
                blank=True,
                null=True,
                on_delete=django.db.models.deletion.CASCADE,
                related_name="cue_sources",
                to=settings.AUTH_USER_MODEL,
            ),
        ),
        migrations.AddField(
            model_name="cuesource",
            name="imported_by",
            field=models.ForeignKey(
                blank=True,
                null=True,
                on_delete=django.db.models.deletion.SET_NULL,
                related_name="+",
                to=settings.AUTH_USER_MODEL,
            ),
        ),
        migrations.AddField(
            model_name="cuesource",
            name="monologue",
            field=models.ForeignKey(
                on_delete=django.db.models.deletion.CASCADE,
                related_name="cue_sources",
                to="studies.monologue",
            ),
        ),
        migrations.AddField(
            model_name="cue",
            name="source",
            field=models.ForeignKey(
                on_delete=django.db.models.deletion.CASCADE,
                related_name="cues",
                to="annotator.cuesource",
            ),
        ),
        migrations.AddConstraint(
            model_name="cuekind",
            constraint=models.UniqueConstraint(
                fields=("study", "name"), name="cue_kind_name_unique_in_study"
            ),
        ),
        migrations.AddConstraint(
            model_name="cuekind",
            constraint=models.CheckConstraint(
                condition=models.Q(("counts_as__in", ["gaze", "gesture"])),
                name="cue_kind_counts_as_known",
            ),
        ),
        migrations.AddConstraint(
            model_name="cuekind",
            constraint=models.CheckConstraint(
                condition=models.Q(("name", ""), _negated=True), name="cue_kind_name_not_empty"
            ),
        ),
        migrations.AddConstraint(
            model_name="cuekind",
            constraint=models.CheckConstraint(
                condition=django.db.models.lookups.LessThanOrEqual(
                    django.db.models.functions.text.Length("name"), 40
                ),
                name="cue_kind_name_max_length",
            ),
        ),
        migrations.AddConstraint(
            model_name="cuesource",
            constraint=models.CheckConstraint(
                condition=models.Q(
                    models.Q(("annotator__isnull", False), ("imported_name", "")),
                    models.Q(
                        ("annotator__isnull", True), models.Q(("imported_name", ""), _negated=True)
                    ),
                    _connector="OR",
                ),
                name="cue_source_annotator_or_import",
            ),
        ),
        migrations.AddConstraint(
            model_name="cuesource",
            constraint=models.UniqueConstraint(
                condition=models.Q(("annotator__isnull", False)),
                fields=("monologue", "annotator"),
                name="one_cue_source_per_annotator_monologue",
            ),
        ),
        migrations.AddConstraint(
            model_name="cue",
            constraint=models.CheckConstraint(
                condition=models.Q(("start_seconds__gte", 0)), name="cue_start_not_negative"
            ),
        ),
        migrations.AddConstraint(
            model_name="cue",
            constraint=models.CheckConstraint(
                condition=models.Q(("start_seconds__lt", models.F("end_seconds"))),
                name="cue_start_before_end",
            ),
        ),
        migrations.RunPython(add_default_kinds, remove_default_kinds),
    ]
