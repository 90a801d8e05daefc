"""The modeling demo: one finished run on the demo study, and seed_demo stays idempotent."""

import io
import json

import pytest
from django.contrib.auth.models import User
from django.core.management import call_command
from django.urls import reverse
from django.utils.html import escape

from annotator.selectors import agreement_summary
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


@pytest.mark.django_db
def test_the_demo_run_records_and_reports_the_annotators_agreement(client, seeded_demo):
    run = ModelRun.objects.get(study=seeded_demo)
    summary = agreement_summary(study=seeded_demo)
    assert summary["available"] and run.agreement["n_annotators"] == 3
    assert run.agreement == {k: v for k, v in summary.items() if k != "available"}
    # The run keeps the agreement of its own data when the annotations change later.
    ModelRun.objects.filter(pk=run.pk).update(agreement={**run.agreement, "fleiss_kappa": 0.5})
    client.force_login(User.objects.get(username="researcher"))
    agreement = client.get(run.get_absolute_url()).content.decode().split("data-agreement>")[1]
    assert agreement.startswith(
        f"Fleiss' κ = 0.50 (3 annotators, {summary['n_items']} utterance × object items); "  # noqa: RUF001
        "Pal et al. 2020: 0.37</dd>"
    )


@pytest.mark.django_db
def test_compare_shows_each_runs_own_kappa(client, seeded_demo):
    from modeling.services.runs import model_run_create

    a = ModelRun.objects.get(study=seeded_demo)
    b = model_run_create(study=seeded_demo, alpha=1, bootstrap=0)
    ModelRun.objects.filter(pk=b.pk).update(agreement={**b.agreement, "fleiss_kappa": 0.5})
    client.force_login(User.objects.get(username="researcher"))
    page = client.get(
        reverse("modeling:compare", args=[seeded_demo.slug]), {"a": a.pk, "b": b.pk}
    ).content.decode()
    kappa = f"{a.agreement['fleiss_kappa']:.2f}"
    assert f"annotators&#x27; Fleiss κ</th><td>{kappa}</td><td>0.50</td>" in page


@pytest.mark.django_db
def test_seed_demo_plans_from_its_own_run_and_the_modeling_page_shows_it(client, seeded_demo):
    from modeling.demo import DEMO_PLAN
    from modeling.models import StudyPlan

    plan = StudyPlan.objects.get(study=seeded_demo)
    assert plan.run == ModelRun.objects.get(study=seeded_demo)
    assert plan.parameters["source"] == "run" and plan.parameters["note"]
    assert [p["participants_per_cell"] for p in plan.result["points"]] == list(DEMO_PLAN["grid"])
    assert plan.result["pair"] == ["csf_uniform", "fsm"]
    call_command("seed_demo", stdout=io.StringIO())
    assert StudyPlan.objects.filter(study=seeded_demo).count() == 1
    client.force_login(User.objects.get(username="researcher"))
    page = client.get(reverse("modeling:study", args=[seeded_demo.slug])).content.decode()
    assert 'id="latest-plan"' in page and escape(plan.answer) in page
    detail = client.get(plan.get_absolute_url()).content.decode()
    assert escape(plan.answer) in detail and escape(plan.parameters["note"]) in detail
    print("demo plan", plan.duration_ms, "ms")


@pytest.mark.django_db
def test_the_second_demo_study_seeds_and_runs_trained_on_the_first(client, seeded_demo):
    from studies.models import Study

    second = Study.objects.get(slug="tea-kitchen")
    assert second.scene_objects.count() == 5 and second.monologues.count() == 3
    runs = {run.train_on: run for run in ModelRun.objects.filter(study=second)}
    assert set(runs) == {"this", "both"} and all(run.is_finished for run in runs.values())
    # Five objects in ten steps: the probe point inside m1's first utterance gives m1 four.
    assert runs["this"].n_predictions == 5 * (4 + 3 + 3)
    assert runs["this"].agreement["n_annotators"] == 3
    [entry] = runs["both"].trained_on
    assert entry["study"] == seeded_demo.slug
    assert (
        runs["both"].evaluation.to_dict()["options"]["train"][0]["fingerprint"]
        == entry["fingerprint"]
    )
    assert "csf_ml" in runs["this"].evaluation.to_dict()["models"]
    assert "csf_ml_loo" in runs["both"].evaluation.to_dict()["models"]
    call_command("seed_demo", stdout=io.StringIO())
    assert ModelRun.objects.filter(study=second).count() == 2
    client.force_login(User.objects.get(username="researcher"))
    page = client.get(runs["both"].get_absolute_url()).content.decode()
    assert "<strong>Trained on:</strong> study" in page and "(ofai-tube, fingerprint" in page


@pytest.mark.django_db
def test_every_demo_run_reads_back_as_the_evaluation_json_it_stored(seeded_demo):
    """A stored run's result writes again exactly the evaluation.json the engine wrote."""
    runs = list(ModelRun.objects.filter(status=ModelRun.Status.FINISHED))
    assert {run.train_on for run in runs} >= {"this", "both"}
    for run in runs:
        stored = json.loads(run.evaluation_json)
        assert run.evaluation.to_dict() == stored
        assert json.dumps(run.evaluation.to_dict(), indent=1, allow_nan=False) + "\n" == (
            run.evaluation_json
        )
