"""A researcher starts a run and a plan that a worker computes in the background, and watches them."""

import threading

import pytest
from django.db import connections

from modeling.engine.io import read_linguistic, read_responses, write_engine_csvs
from modeling.engine.simulate import simulate_study
from modeling.imports import engine_data_import
from modeling.models import ModelRun, StudyPlan
from modeling.services import runs
from tests.browser.test_csp import violations  # noqa: F401  (the fixture)
from tests.worker import queue_worker

pytestmark = pytest.mark.django_db(transaction=True)


@pytest.fixture
def sim_study(tmp_path):
    simulated = simulate_study(n_annotators=1, annotator_noise=0.0, seed=5)
    linguistic, responses = write_engine_csvs(simulated.linguistic, simulated.responses, tmp_path)
    study, _, _ = engine_data_import(
        slug="sim",
        linguistic=read_linguistic(linguistic),
        responses=read_responses(responses),
        create=True,
    )
    return study


@pytest.fixture
def worker(database_tasks):
    """Run a queue worker in a thread, on the live server's database, for the test's length."""
    running = queue_worker(worker_id="browser-test", batch=False, interval=0.2)

    def work() -> None:
        try:
            running.run()
        finally:
            connections.close_all()

    thread = threading.Thread(target=work, name="worker", daemon=True)
    thread.start()
    yield thread
    running.running = False  # the worker stops after its current task or pause
    thread.join(timeout=60)


@pytest.fixture
def slow_bootstrap(monkeypatch):
    """Make each chunk of 100 bootstrap replicates take 40 ms, so that the run is seen running.

    The paper-size study's 20,000 replicates take a fraction of a second; a large study would
    take as long as this without making the test import one.
    """
    real = runs.evaluate

    def evaluate(*args, progress=None, **kwargs):
        def slowed(done, total, stage):
            if stage == "bootstrap replicates":
                threading.Event().wait(0.04)
            progress(done, total, stage)

        return real(*args, progress=slowed if progress else None, **kwargs)

    monkeypatch.setattr(runs, "evaluate", evaluate)


def test_a_background_run_shows_its_progress_then_the_report(
    page, login, sim_study, worker, slow_bootstrap
):
    from tests.factories import ResearcherFactory

    login(ResearcherFactory().username)
    page.goto(f"/modeling/{sim_study.slug}/")
    page.fill("#id_bootstrap", "20000")
    page.click("button:has-text('Train and evaluate')")
    page.wait_for_selector("#background-progress")
    run = ModelRun.objects.get()
    assert page.url.endswith(run.get_absolute_url())
    # A mark on the window is lost if the page reloads: the bar must move without reloading.
    page.evaluate("window.stillTheSamePage = true")
    page.wait_for_function(
        "() => document.querySelector('[data-progress-text]').textContent"
        ".startsWith('bootstrap replicates')",
        timeout=60_000,
    )
    text = page.inner_text("[data-progress-text]")
    assert page.inner_text("[data-status-label]") == "Running"
    assert text.endswith("of 20000")
    first = int(page.get_attribute("[data-progress-bar]", "value") or 0)
    page.wait_for_function(
        f"() => Number(document.querySelector('[data-progress-bar]').value) > {first}",
        timeout=30_000,
    )
    assert page.evaluate("window.stillTheSamePage") is True
    assert int(page.get_attribute("[data-progress-bar]", "max")) == 20000
    # Then the page turns into the report.
    page.wait_for_selector("#accuracy-table", timeout=120_000)
    assert page.locator("#accuracy-table tbody tr").count() == 6
    run.refresh_from_db()
    assert run.status == "finished" and run.evaluation.to_dict()["bootstrap"]["resamples"] == 20000
    page.goto(f"/modeling/{sim_study.slug}/")
    assert page.inner_text("#runs-table [data-state]") == "finished"


def test_the_plan_page_accepts_a_csf_ml_pair_and_shows_the_plan(page, login, sim_study, worker):
    from tests.factories import ResearcherFactory

    login(ResearcherFactory().username)
    page.goto(f"/modeling/{sim_study.slug}/plan/")
    page.select_option("#id_source", "simulator")
    page.fill("#id_grid", "2, 4")
    page.fill("#id_replicates", "2")
    page.select_option("#id_pair", "csf_ml:fsm")
    page.click("button:has-text('Simulate')")
    page.wait_for_selector("#background-progress, #plan-answer")
    plan = StudyPlan.objects.get()
    assert page.url.endswith(plan.get_absolute_url())
    page.wait_for_selector("#plan-answer", timeout=120_000)
    assert "csf_ml vs fsm" in page.inner_text("#plan-answer")
    assert page.locator("#plan-table tbody tr").count() == 2
    plan.refresh_from_db()
    assert (plan.status, plan.progress_done, plan.progress_total) == ("finished", 4, 4)


def test_a_plan_of_several_simulated_designs_says_what_its_interval_covers(
    page, login, sim_study, worker
):
    from tests.factories import ResearcherFactory

    login(ResearcherFactory().username)
    page.goto(f"/modeling/{sim_study.slug}/plan/")
    page.select_option("#id_source", "simulator")
    page.fill("#id_grid", "2, 4")
    page.fill("#id_replicates", "3")
    page.fill("#id_seed", "2")
    page.fill("#id_design_seed", "5")
    page.fill("#id_designs", "2")
    page.click("button:has-text('Simulate')")
    page.wait_for_selector("#plan-answer", timeout=120_000)
    plan = StudyPlan.objects.get()
    assert (plan.progress_done, plan.progress_total) == (12, 12)
    interval = page.inner_text("#plan-interval")
    assert "mean over 2 simulated designs (design seeds 5-6), 3 simulated crowds each" in interval
    assert "2 simulated designs (design seeds 5, 6)" in page.inner_text("main")
    assert page.locator("#plan-table thead th:has-text('Power per design')").count() == 1
    assert page.locator("#plan-table tbody tr").count() == 2


@pytest.mark.strict_csp
def test_the_progress_page_follows_the_run_under_the_apps_policy(
    page,
    login,
    sim_study,
    database_tasks,
    violations,  # noqa: F811 (the imported fixture)
):
    from tests.factories import ResearcherFactory

    run = runs.model_run_enqueue(study=sim_study, bootstrap=0)  # no worker takes it
    login(ResearcherFactory().username)
    page.goto(run.get_absolute_url())
    page.wait_for_selector("[data-status-label]:has-text('Queued')")
    ModelRun.objects.filter(pk=run.pk).update(
        status="running", progress_stage="csf_ml folds", progress_done=5, progress_total=32
    )
    page.wait_for_selector("[data-progress-text]:has-text('csf_ml folds 5 of 32')")
    assert page.inner_text("[data-status-label]") == "Running"
    assert page.get_attribute("[data-progress-bar]", "value") == "5"
    assert violations == []
