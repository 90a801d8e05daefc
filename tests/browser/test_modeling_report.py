"""A researcher starts a model run from the study's modeling page and reads the report."""

import pytest

from modeling.engine.io import read_linguistic, read_responses, write_engine_csvs
from modeling.engine.simulate import simulate_study
from modeling.models import ModelRun


@pytest.mark.django_db(transaction=True)
def test_researcher_starts_a_run_and_sees_table_and_figure(page, login, tmp_path):
    from modeling.imports import engine_data_import
    from tests.factories import ResearcherFactory

    simulated = simulate_study(n_annotators=1, annotator_noise=0.0, seed=5)
    linguistic, responses = write_engine_csvs(simulated.linguistic, simulated.responses, tmp_path)
    engine_data_import(
        slug="sim",
        linguistic=read_linguistic(linguistic),
        responses=read_responses(responses),
        create=True,
    )
    researcher = ResearcherFactory()
    login(researcher.username)
    page.goto("/")
    page.click("text=Model runs and reports")
    page.fill("#id_bootstrap", "100")
    page.click("button:has-text('Train and evaluate')")
    page.wait_for_selector("#accuracy-table")
    assert ModelRun.objects.count() == 1
    # The five models of the paper's protocol and the maximum-likelihood CSF.
    assert page.locator("#accuracy-table tbody tr").count() == 6
    assert "U-model" in page.inner_text("#accuracy-table")
    figure = page.locator("figure[data-figure=accuracy] img")
    figure.scroll_into_view_if_needed()
    page.wait_for_function(
        "() => { const i = document.querySelector('figure[data-figure=accuracy] img');"
        " return i && i.complete && i.naturalWidth > 0; }"
    )
    # The prediction filters hide rows without reloading.
    total = page.locator("#predictions-table tbody tr:visible").count()
    page.select_option("select[name=monologue]", "m1")
    assert page.locator("#predictions-table tbody tr:visible").count() == total // 4
    assert "of 128 predictions" in page.inner_text("[data-count]")


@pytest.mark.django_db(transaction=True)
def test_compare_warns_before_showing_a_difference_on_other_data(page, login, tmp_path):
    from modeling.imports import engine_data_import
    from modeling.services.runs import model_run_create
    from survey.models import Participant
    from tests.factories import ResearcherFactory

    simulated = simulate_study(n_annotators=1, annotator_noise=0.0, n_participants=96, seed=6)
    linguistic, responses = write_engine_csvs(simulated.linguistic, simulated.responses, tmp_path)
    study, _, _ = engine_data_import(
        slug="sim",
        linguistic=read_linguistic(linguistic),
        responses=read_responses(responses),
        create=True,
    )
    before = model_run_create(study=study, bootstrap=0)
    Participant.objects.filter(study=study).order_by("pk").first().delete()
    after = model_run_create(study=study, bootstrap=0)
    login(ResearcherFactory().username)
    page.goto("/modeling/sim/compare/")
    page.select_option("#id_a", str(before.pk))
    page.select_option("#id_b", str(after.pk))
    page.click("button:has-text('Compare')")
    warning = page.locator(".compare-warning")
    n = before.evaluation.to_dict()["n_participants"]
    assert f"different data ({n} vs {n - 1} participants" in warning.inner_text()
    # The warning comes before any difference is shown.
    assert warning.bounding_box()["y"] < page.locator("#compare-accuracy").bounding_box()["y"]
    page.select_option("#id_b", str(before.pk))
    page.click("button:has-text('Compare')")
    assert (
        f"Run #{before.pk} is compared with itself" in page.locator(".compare-warning").inner_text()
    )


@pytest.mark.django_db(transaction=True)
def test_trajectory_figures_keep_their_room_while_they_are_drawn(page, login, tmp_path):
    from modeling.imports import engine_data_import
    from modeling.services.runs import model_run_create
    from tests.factories import ResearcherFactory

    simulated = simulate_study(n_annotators=1, annotator_noise=0.0, n_participants=96, seed=7)
    linguistic, responses = write_engine_csvs(simulated.linguistic, simulated.responses, tmp_path)
    study, _, _ = engine_data_import(
        slug="sim",
        linguistic=read_linguistic(linguistic),
        responses=read_responses(responses),
        create=True,
    )
    run = model_run_create(study=study, bootstrap=0)
    held = []
    page.route("**/figures/trajectories-*.svg", lambda route: held.append(route))
    login(ResearcherFactory().username)
    page.goto(run.get_absolute_url())
    figure = page.locator("figure[data-figure=trajectories-m1]")
    figure.scroll_into_view_if_needed()
    frame = figure.locator(".figure-frame")
    before = frame.bounding_box()
    assert figure.locator(".figure-placeholder").is_visible()
    assert before["height"] > 300, before  # the room of the picture, not a collapsed line
    for _ in range(100):  # the lazy image asks for its picture once it is near the viewport
        if held:
            break
        page.wait_for_timeout(50)
    assert held
    for route in held:
        route.continue_()
    page.wait_for_function(
        "() => { const i = document.querySelector('figure[data-figure=trajectories-m1] img');"
        " return i.complete && i.naturalWidth > 0; }"
    )
    after = frame.bounding_box()
    assert abs(after["height"] - before["height"]) <= 1 and abs(after["y"] - before["y"]) <= 1


@pytest.mark.django_db(transaction=True)
def test_report_tables_line_up_and_the_predictions_box_scrolls_by_keyboard(page, login, tmp_path):
    from modeling.imports import engine_data_import
    from modeling.services.runs import model_run_create
    from tests.factories import ResearcherFactory

    simulated = simulate_study(n_annotators=1, annotator_noise=0.0, n_participants=96, seed=8)
    linguistic, responses = write_engine_csvs(simulated.linguistic, simulated.responses, tmp_path)
    study, _, _ = engine_data_import(
        slug="sim",
        linguistic=read_linguistic(linguistic),
        responses=read_responses(responses),
        create=True,
    )
    run = model_run_create(study=study, bootstrap=0)
    page.set_viewport_size({"width": 1600, "height": 900})
    login(ResearcherFactory().username)
    page.goto(run.get_absolute_url())
    # The figures above the tables are drawn on request and move the tables as they arrive.
    page.locator("#table figure img").scroll_into_view_if_needed()
    page.wait_for_load_state("networkidle")
    tables = ("#csf-table", "#ml-table", "#fsm-table")
    for table in tables:
        labels = page.locator(f"{table} tbody th[scope=row]").all_inner_texts()
        assert labels[0] == "(I, N)" and labels[-1] == "(F, T)" and len(labels) == 9, table
    for k in range(1, 10):
        boxes = [page.locator(f"{t} tbody tr:nth-child({k})").bounding_box() for t in tables]
        assert max(b["y"] for b in boxes) - min(b["y"] for b in boxes) <= 1, (k, boxes)
        assert max(b["height"] for b in boxes) - min(b["height"] for b in boxes) <= 1, (k, boxes)
    # The paper's FSM value says it is the paper's variant W.
    assert "FSM W" in page.inner_text("#accuracy-table tr[data-model=fsm] td.paper")
    # The predictions' scroll box is reached with Tab and scrolled with the arrow keys.
    box = page.locator("#predictions .scroll")
    page.focus("select[name=wrong]")
    page.keyboard.press("Tab")
    assert box.evaluate("el => el === document.activeElement")
    for _ in range(5):
        page.keyboard.press("ArrowDown")
    assert box.evaluate("el => el.scrollTop") > 0


def _sim_study(tmp_path, seed, **simulated):
    """Import a simulated study sim in the engine's format and return it."""
    from modeling.imports import engine_data_import

    simulated = simulate_study(n_annotators=1, annotator_noise=0.0, seed=seed, **simulated)
    linguistic, responses = write_engine_csvs(simulated.linguistic, simulated.responses, tmp_path)
    study, _, _ = engine_data_import(
        slug="sim",
        linguistic=read_linguistic(linguistic),
        responses=read_responses(responses),
        create=True,
    )
    return study


@pytest.mark.django_db(transaction=True)
@pytest.mark.parametrize("viewport", [(1366, 768), (390, 844)], ids=["desktop", "phone"])
def test_every_select_of_the_run_form_lies_inside_its_card(page, login, tmp_path, viewport):
    from tests.factories import ResearcherFactory

    _sim_study(tmp_path, seed=9, n_participants=48)
    page.set_viewport_size({"width": viewport[0], "height": viewport[1]})
    login(ResearcherFactory().username)
    page.goto("/modeling/sim/")
    card = page.locator("section.card", has=page.locator("#run-form")).bounding_box()
    selects = page.locator("#run-form select:visible")
    assert selects.count() >= 3  # FSM variant, Q1-only coding, linguistic statuses
    for k in range(selects.count()):
        box = selects.nth(k).bounding_box()
        name = selects.nth(k).get_attribute("name")
        assert card["x"] <= box["x"] and box["x"] + box["width"] <= card["x"] + card["width"], (
            name,
            box,
            card,
        )
    # Nothing of the page is wider than the window, which would scroll it sideways.
    assert page.evaluate("() => document.documentElement.scrollWidth") <= viewport[0]


@pytest.mark.django_db(transaction=True)
def test_a_plan_short_of_its_power_says_so_plainly(page, login, tmp_path):
    from modeling.services.plans import plan_create
    from tests.factories import ResearcherFactory

    study = _sim_study(tmp_path, seed=10, n_participants=48)
    # One or two participants per cell are too few to tell the two CSFs apart.
    pair = ["csf_uniform", "csf_informed"]
    plan = plan_create(study=study, grid=[1, 2], replicates=10, pair=pair)
    login(ResearcherFactory().username)
    page.goto(plan.get_absolute_url())
    power = plan.result["points"][-1]["power"]
    answer = page.inner_text("#plan-answer")
    assert power < 0.8
    assert answer.startswith(f"Not reached within 2 per cell: power {power:.2f} at 2, "), answer
    assert "below the 80 % asked of the exact McNemar test of csf_uniform vs csf_informed" in answer
    assert "grid's largest" not in answer


@pytest.mark.django_db(transaction=True)
def test_a_small_study_is_flagged_on_the_report_and_compare_pages(page, login, tmp_path):
    from modeling.services.runs import model_run_create
    from survey.models import SurveySettings
    from tests.factories import ResearcherFactory

    study = _sim_study(tmp_path, seed=11, n_participants=12, n_monologues=2, n_utterances=3)
    SurveySettings.objects.update_or_create(study=study, defaults={"target_per_cell": 14})
    a = model_run_create(study=study, bootstrap=0)
    b = model_run_create(study=study, bootstrap=0, fsm="D")
    login(ResearcherFactory().username)
    page.goto(a.get_absolute_url())
    banner = page.locator("[data-small-sample]")
    assert banner.is_visible()
    text = banner.inner_text()
    assert "Below the study's target of 14 participants per cell" in text
    assert "95% Clopper-Pearson intervals are up to" in text
    # Read before the accuracies that it qualifies.
    assert banner.bounding_box()["y"] < page.locator("#accuracy-table").bounding_box()["y"]
    page.goto(f"/modeling/sim/compare/?a={a.pk}&b={b.pk}")
    banners = page.locator("[data-small-sample]")
    assert banners.count() == 2
    assert f"Small sample, run A #{a.pk}" in banners.nth(0).inner_text()
    assert f"Small sample, run B #{b.pk}" in banners.nth(1).inner_text()
    assert (
        banners.nth(1).bounding_box()["y"] < page.locator("#compare-accuracy").bounding_box()["y"]
    )


@pytest.mark.django_db(transaction=True)
def test_the_demo_study_of_the_paper_s_size_is_not_flagged(page, login, seeded_demo):
    from modeling.models import ModelRun

    runs = ModelRun.objects.filter(study=seeded_demo, status=ModelRun.Status.FINISHED)
    pks = sorted(runs.values_list("pk", flat=True))
    login("researcher", "demo-researcher")
    page.goto(f"/modeling/{seeded_demo.slug}/runs/{pks[0]}/")
    assert page.locator("#accuracy-table").is_visible()
    assert page.locator("[data-small-sample]").count() == 0
    page.goto(f"/modeling/{seeded_demo.slug}/compare/?a={pks[0]}&b={pks[-1]}")
    assert page.locator("#compare-accuracy").is_visible()
    assert page.locator("[data-small-sample]").count() == 0
