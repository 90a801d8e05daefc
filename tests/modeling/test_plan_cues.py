"""Planning csf_mm_ml vs csf_ml: from the simulator's crowd that reacts to cues, or a pilot with cues."""

import pytest
from django.urls import reverse
from django.utils.html import escape

from modeling.models import ModelRun, StudyPlan
from modeling.services.errors import ModelingError
from modeling.services.plans import plan_create
from studies.models import Study

pytestmark = pytest.mark.django_db

CUE_FORM = {
    "grid": "2",
    "replicates": 2,
    "pair": "csf_mm_ml:csf_ml",
    "power": 0.8,
    "seed": 0,
    "cue_strength": 0.9,
}


def test_the_planner_plans_csf_mm_ml_against_csf_ml_from_the_simulator(
    client, researcher, finished_run
):
    client.force_login(researcher)
    url = reverse("modeling:plan", args=[finished_run.study.slug])
    page = client.get(url).content.decode()
    assert '<option value="csf_mm_ml:csf_ml">csf_mm_ml vs csf_ml</option>' in page
    response = client.post(url, {**CUE_FORM, "source": "simulator"})
    plan = StudyPlan.objects.get()
    assert response.status_code == 302, response.content.decode()
    assert plan.status == "finished", plan.error
    assert plan.result["pair"] == ["csf_mm_ml", "csf_ml"]
    assert plan.result["design"]["cues"] is True
    assert plan.parameters["cue_strength"] == 0.9
    assert "csf_mm_ml" in client.get(plan.get_absolute_url()).content.decode()


def test_a_plan_without_a_cue_strength_takes_the_default(
    client, researcher, finished_run, database_tasks
):
    # Queued, not computed: the default is in the plan's parameters from the start.
    client.force_login(researcher)
    url = reverse("modeling:plan", args=[finished_run.study.slug])
    data = {k: v for k, v in CUE_FORM.items() if k != "cue_strength"}
    assert client.post(url, {**data, "source": "simulator"}).status_code == 302
    assert StudyPlan.objects.get().parameters["cue_strength"] == 0.5


@pytest.mark.parametrize(
    ("strength", "message"),
    [(1.5, "less than or equal to 1"), (-0.1, "greater than or equal to 0"), ("x", "number")],
)
def test_a_bad_cue_strength_is_refused_and_writes_nothing(
    client, researcher, finished_run, strength, message
):
    client.force_login(researcher)
    url = reverse("modeling:plan", args=[finished_run.study.slug])
    response = client.post(url, {**CUE_FORM, "source": "simulator", "cue_strength": strength})
    assert response.status_code == 400 and escape(message) in response.content.decode()
    assert not StudyPlan.objects.exists()
    with pytest.raises(ModelingError, match="cue strength must be a number from 0 to 1"):
        plan_create(
            study=finished_run.study, grid=[2], replicates=2, pair=CUE_FORM["pair"].split(":"),
            cue_strength=2,
        )  # fmt: skip
    assert not StudyPlan.objects.exists()


def test_a_pilot_without_cues_is_refused_for_the_cue_pair(client, researcher, finished_run):
    client.force_login(researcher)
    url = reverse("modeling:plan", args=[finished_run.study.slug])
    response = client.post(url, {**CUE_FORM, "source": str(finished_run.pk)})
    assert response.status_code == 400
    assert (
        escape(f"Run #{finished_run.pk} was evaluated without cues: plan csf_mm_ml vs csf_ml")
        in response.content.decode()
    )
    assert not StudyPlan.objects.exists()


def test_a_pilot_with_cues_plans_the_cue_pair_from_its_own_crowd(seeded_demo):
    tea = Study.objects.get(slug="tea-kitchen")
    run = ModelRun.objects.get(study=tea, train_on="this")
    plan = plan_create(study=tea, run=run, grid=[2], replicates=2, pair=["csf_mm_ml", "csf_ml"])
    assert plan.status == "finished", plan.error
    assert plan.result["design"]["cues"] is True and plan.result["design"]["source"] == "pilot"
    assert "cue_strength" not in plan.parameters
