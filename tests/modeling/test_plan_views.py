"""The plan pages: access per role, simulating a plan from a run or the simulator, validation."""

import pytest
from django.urls import reverse
from django.utils.html import escape

from modeling.models import StudyPlan
from modeling.services.errors import ModelingError
from modeling.services.plans import plan_create
from tests.factories import UserFactory
from tests.modeling.factories import FailedModelRunFactory

pytestmark = pytest.mark.django_db

# Small enough to stay quick.
PLAN_FORM = {
    "grid": "2, 4",
    "replicates": 5,
    "pair": "csf_uniform:fsm",
    "power": 0.8,
    "seed": 0,
}


@pytest.fixture
def plan(finished_run):
    return plan_create(study=finished_run.study, run=finished_run, grid=[2, 3], replicates=4)


def _get_urls(plan):
    slug, pk = plan.study.slug, plan.pk
    return [
        reverse("modeling:plan", args=[slug]),
        reverse("modeling:plan_detail", args=[slug, pk]),
        reverse("modeling:plan_figure", args=[slug, pk, "svg"]),
    ]


def test_plan_pages_are_for_researchers_only(client, plan, annotator, researcher):
    for url in _get_urls(plan):
        response = client.get(url)
        assert response.status_code == 302 and "/accounts/login/" in response["Location"], url
    for user in (annotator, UserFactory()):
        client.force_login(user)
        for url in _get_urls(plan):
            assert client.get(url).status_code == 403, url
    client.force_login(researcher)
    for url in _get_urls(plan):
        assert client.get(url).status_code == 200, url


def test_only_a_researcher_may_make_a_plan(client, finished_run, annotator):
    url = reverse("modeling:plan", args=[finished_run.study.slug])
    data = {**PLAN_FORM, "source": str(finished_run.pk)}
    response = client.post(url, data)
    assert response.status_code == 302 and "/accounts/login/" in response["Location"]
    client.force_login(annotator)
    assert client.post(url, data).status_code == 403
    assert not StudyPlan.objects.exists()


def test_researcher_plans_from_a_run_and_sees_answer_figure_and_table(
    client, finished_run, researcher
):
    client.force_login(researcher)
    slug = finished_run.study.slug
    page = client.get(reverse("modeling:plan", args=[slug])).content.decode()
    assert f'<option value="{finished_run.pk}" selected>' in page
    response = client.post(
        reverse("modeling:plan", args=[slug]), {**PLAN_FORM, "source": str(finished_run.pk)}
    )
    made = StudyPlan.objects.get()
    assert response.status_code == 302 and response["Location"] == made.get_absolute_url()
    assert made.run == finished_run and made.created_by == researcher
    assert made.parameters["grid"] == [2, 4] and made.parameters["replicates"] == 5
    assert [p["participants_per_cell"] for p in made.result["points"]] == [2, 4]
    detail = client.get(made.get_absolute_url()).content.decode()
    assert escape(made.answer) in detail and 'id="plan-table"' in detail
    for fmt, kind in (("svg", "image/svg+xml"), ("png", "image/png"), ("pdf", "application/pdf")):
        url = reverse("modeling:plan_figure", args=[slug, made.pk, fmt]) + "?download=1"
        figure = client.get(url)
        assert figure.status_code == 200 and figure["Content-Type"] == kind
        assert f"plan-{made.pk}-power.{fmt}" in figure["Content-Disposition"]
    study_page = client.get(reverse("modeling:study", args=[slug])).content.decode()
    assert 'id="latest-plan"' in study_page and escape(made.answer) in study_page


def test_researcher_plans_from_the_simulator(client, finished_run, researcher):
    client.force_login(researcher)
    url = reverse("modeling:plan", args=[finished_run.study.slug])
    assert client.post(url, {**PLAN_FORM, "source": "simulator"}).status_code == 302
    made = StudyPlan.objects.get()
    assert made.run is None and made.result["design"]["source"] == "simulator"
    assert made.source_label == "the simulator's defaults"
    # The simulator's defaults are the paper's shape: 4 monologues x 4 prefixes.
    assert made.result["points"][0]["participants"] == 2 * 16


@pytest.mark.parametrize(
    "change, message",
    [
        ({"grid": "2, x"}, "Give whole numbers separated by commas"),
        ({"grid": "4, 2"}, "in increasing order, without repeats"),
        ({"grid": "0, 2"}, "at least 1 participant per cell"),
        ({"grid": ""}, "This field is required"),
        ({"grid": "2, 500"}, "at most 200 participants per cell here"),
        ({"grid": ",".join(map(str, range(1, 12)))}, "grid may have at most 10 sizes"),
        ({"grid": "1,2,3,4,5,6", "replicates": 400}, "grid sizes times replicates must be at most"),
        ({"replicates": 0}, "greater than or equal to 1"),
        ({"replicates": 401}, "less than or equal to 400"),
        ({"power": 1.2}, "less than or equal to 0.99"),
        ({"pair": "fsm:fsm"}, "Select a valid choice"),
        ({"source": "999999"}, "Select a valid choice"),
    ],
)
def test_plan_form_rejects_bad_input_and_writes_nothing(
    client, finished_run, researcher, change, message
):
    client.force_login(researcher)
    url = reverse("modeling:plan", args=[finished_run.study.slug])
    response = client.post(url, {**PLAN_FORM, "source": str(finished_run.pk), **change})
    assert response.status_code == 400
    assert escape(message) in response.content.decode()
    assert not StudyPlan.objects.exists()


def test_a_failed_run_is_no_pilot(client, finished_run, researcher):
    failed = FailedModelRunFactory(study=finished_run.study)
    client.force_login(researcher)
    url = reverse("modeling:plan", args=[finished_run.study.slug])
    response = client.post(url, {**PLAN_FORM, "source": str(failed.pk)})
    assert response.status_code == 400 and "Select a valid choice" in response.content.decode()
    with pytest.raises(ModelingError, match="needs a finished run"):
        plan_create(study=finished_run.study, run=failed, grid=[2], replicates=2)
    assert not StudyPlan.objects.exists()


def test_a_run_of_another_study_is_refused(finished_run, demo_study):
    with pytest.raises(ModelingError, match="is not a run of"):
        plan_create(study=demo_study, run=finished_run, grid=[2], replicates=2)
    assert not StudyPlan.objects.exists()


def test_unknown_plan_is_404(client, plan, researcher):
    client.force_login(researcher)
    slug = plan.study.slug
    assert client.get(reverse("modeling:plan_detail", args=[slug, plan.pk + 1])).status_code == 404
    other = reverse("modeling:plan_detail", args=["no-such-study", plan.pk])
    assert client.get(other).status_code == 404


def test_a_csf_ml_pair_is_planned_now_that_plans_run_in_the_background(
    client, researcher, finished_run
):
    client.force_login(researcher)
    url = reverse("modeling:plan", args=[finished_run.study.slug])
    data = {**PLAN_FORM, "grid": "2", "replicates": 2, "pair": "csf_ml:fsm", "source": "simulator"}
    response = client.post(url, data)
    plan = StudyPlan.objects.get()
    assert response.status_code == 302 and response["Location"] == plan.get_absolute_url()
    assert plan.status == "finished" and plan.result["pair"] == ["csf_ml", "fsm"]
    assert (plan.progress_done, plan.progress_total) == (2, 2)
    assert "participants per cell" in client.get(plan.get_absolute_url()).content.decode()


def test_a_simulator_plan_averages_over_designs_and_says_what_its_interval_covers(
    client, finished_run, researcher
):
    client.force_login(researcher)
    url = reverse("modeling:plan", args=[finished_run.study.slug])
    form = {**PLAN_FORM, "source": "simulator", "replicates": 3, "design_seed": 4, "designs": 3}
    assert client.post(url, form).status_code == 302
    made = StudyPlan.objects.get()
    assert made.parameters["designs"] == 3 and made.parameters["design_seed"] == 4
    assert made.result["designs"] == 3 and made.result["design_seeds"] == [4, 5, 6]
    assert made.result["variation"] == "crowd and design"
    assert made.progress_total == 2 * 3 * 3
    point = made.result["points"][0]
    assert point["replicates"] == 9 and len(point["design_powers"]) == 3
    detail = client.get(made.get_absolute_url()).content.decode()
    assert 'id="plan-interval"' in detail and escape(made.result["interval"]) in detail
    assert "3 simulated designs (design seeds 4, 5, 6)" in detail
    assert "Power per design" in detail


def test_the_crowd_seed_leaves_the_simulated_design_alone(client, finished_run, researcher):
    client.force_login(researcher)
    url = reverse("modeling:plan", args=[finished_run.study.slug])
    for seed in (0, 1):
        form = {**PLAN_FORM, "source": "simulator", "replicates": 3, "seed": seed}
        assert client.post(url, form).status_code == 302
    first, second = StudyPlan.objects.order_by("pk")
    assert first.result["design"] == second.result["design"]
    assert first.result["design"]["design_seed"] == 0 and second.result["seed"] == 1
    detail = client.get(first.get_absolute_url()).content.decode()
    assert "design seed 0, crowd seed 0" in detail
    assert "crowds&#x27; variation only" in detail


def test_a_run_plan_records_no_design_seed(finished_run):
    made = plan_create(study=finished_run.study, run=finished_run, grid=[2], replicates=2)
    assert made.parameters["design_seed"] is None and made.parameters["designs"] == 1
    assert "the pilot's own design" in made.result["interval"]


@pytest.mark.parametrize(
    "source, change, message",
    [
        ("run", {"designs": 2}, "Several designs need the simulator"),
        ("run", {"design_seed": 1}, "A design seed is for the simulator"),
        ("simulator", {"designs": 0}, "greater than or equal to 1"),
        ("simulator", {"designs": 21}, "less than or equal to 20"),
        ("simulator", {"design_seed": -1}, "greater than or equal to 0"),
        ("simulator", {"design_seed": "x"}, "Enter a whole number"),
        (
            "simulator",
            {"grid": "2, 4", "replicates": 100, "designs": 11},
            "grid sizes times replicates times designs must be at most 2000",
        ),
    ],
)
def test_plan_form_rejects_bad_design_options_and_writes_nothing(
    client, finished_run, researcher, source, change, message
):
    client.force_login(researcher)
    url = reverse("modeling:plan", args=[finished_run.study.slug])
    chosen = str(finished_run.pk) if source == "run" else "simulator"
    response = client.post(url, {**PLAN_FORM, "source": chosen, **change})
    assert response.status_code == 400
    assert escape(message) in response.content.decode()
    assert not StudyPlan.objects.exists()


def test_the_service_refuses_bad_designs(finished_run):
    with pytest.raises(ModelingError) as raised:
        plan_create(study=finished_run.study, designs=True, design_seed=-3)
    assert raised.value.problems[:2] == [
        "designs must be a whole number from 1 to 20, not True.",
        "design seed must be a whole number from 0 to 4294967295, not -3.",
    ]
    assert not StudyPlan.objects.exists()
