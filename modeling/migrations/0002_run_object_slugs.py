"""Store on each run the objects it was trained on, filling existing runs from their study."""

from django.db import migrations, models


def fill_object_slugs(apps, schema_editor):
    """Give every existing run its study's current scene objects, the best record there is."""
    ModelRun = apps.get_model("modeling", "ModelRun")
    SceneObject = apps.get_model("studies", "SceneObject")
    runs = list(ModelRun.objects.only("id", "study_id"))
    for run in runs:
        run.object_slugs = list(
            SceneObject.objects.filter(study_id=run.study_id)
            .order_by("order")
            .values_list("slug", flat=True)
        )
    ModelRun.objects.bulk_update(runs, ["object_slugs"])


class Migration(migrations.Migration):
    dependencies = [("modeling", "0001_initial"), ("studies", "0002_roles")]

    operations = [
        migrations.AddField(
            model_name="modelrun",
            name="object_slugs",
            field=models.JSONField(
                blank=True,
                default=list,
                help_text="Slugs of the study's scene objects the run was trained on, in their order.",
            ),
        ),
        migrations.RunPython(fill_object_slugs, migrations.RunPython.noop),
    ]
