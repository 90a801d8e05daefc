"""Data migrations of modeling: existing runs get the objects their robots are answered with."""

import importlib

import pytest
from django.apps import apps

from modeling.models import ModelRun

run_object_slugs = importlib.import_module("modeling.migrations.0002_run_object_slugs")


@pytest.mark.django_db
def test_existing_runs_get_their_studys_objects_in_order(finished_run):
    ModelRun.objects.filter(pk=finished_run.pk).update(object_slugs=[])
    run_object_slugs.fill_object_slugs(apps, None)
    finished_run.refresh_from_db()
    assert finished_run.object_slugs == [f"o{k}" for k in range(1, 9)]
