"""Create the robot group: machine accounts that may only call the engine's observe step."""

from django.db import migrations


def create_group(apps, schema_editor):
    apps.get_model("auth", "Group").objects.get_or_create(name="robot")


def delete_group(apps, schema_editor):
    apps.get_model("auth", "Group").objects.filter(name="robot").delete()


class Migration(migrations.Migration):
    dependencies = [("studies", "0002_roles")]
    operations = [migrations.RunPython(create_group, delete_group)]
