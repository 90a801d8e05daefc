"""The modeling demo: one finished run on the demo study, and seed_demo stays idempotent."""

import io

import pytest
from django.core.management import call_command

from modeling.demo import seed_demo
from modeling.models import ModelRun


@pytest.mark.django_db
def test_seed_demo_makes_one_finished_run(seeded_demo):
    runs = ModelRun.objects.filter(study=seeded_demo)
    assert runs.count() == 1
    run = runs.get()
    assert run.is_finished and run.n_predictions > 0
    call_command("seed_demo", stdout=io.StringIO())
    assert ModelRun.objects.filter(study=seeded_demo).count() == 1


@pytest.mark.django_db
def test_seed_demo_skips_a_study_without_responses(demo_study):
    out = io.StringIO()
    seed_demo(study=demo_study, stdout=out)
    assert "No demo model run" in out.getvalue()
    assert not ModelRun.objects.exists()
