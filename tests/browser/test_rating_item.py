"""The rating item in Chromium: a participant rates a continuation on a laptop and a phone, and a
researcher sets up the continuations, takes a run's forms and reads the rating analysis."""

import re

import pytest

from modeling.models import ModelRun
from survey.models import Continuation, Participant, Rating, SourceForm, State, SurveyItems
from tests.browser.axe import serious_violations
from tests.browser.contexts import browser_context
from tests.browser.test_participant_screen import inside
from tests.browser.test_survey_flow import only_cell
from tests.modeling.test_rating_forms import finished
from tests.modeling.test_rating_report import rate_everyone
from tests.survey.factories import SurveySettingsFactory, Walker
from tests.survey.rating_fixtures import rating_set_up, run_choices

pytestmark = pytest.mark.django_db(transaction=True)

WORDS = {"rfs_tree": "that tube", "rfs_indefinite": "a tube", "human": "this tube"}


def walker_at_rating(study, items: str) -> Walker:
    """Return a walker whose participant has heard the prefix (and answered, with both)."""
    SurveySettingsFactory(study=study, memorise_seconds=1)
    rating_set_up(study, items=items)
    only_cell(study, "m1", 2)
    walker = Walker(study)
    assert walker.consent().status_code == 302
    assert walker.memorise().status_code == 302
    assert walker.listen().status_code == 302
    if items == SurveyItems.BOTH:
        walker.answer_both()
    assert walker.refresh().state == State.RATING
    return walker


def no_sideways_scroll(page) -> None:
    assert page.evaluate("() => document.documentElement.scrollWidth <= window.innerWidth")


def test_a_participant_rates_the_continuation_by_keyboard_on_a_laptop(page, demo_study):
    page.set_viewport_size({"width": 1366, "height": 768})
    walker = walker_at_rating(demo_study, SurveyItems.BOTH)
    source = walker.participant.rating_source
    page.goto(walker.url("rate"))
    progress = " ".join(page.locator("[data-progress]").text_content().split())
    assert progress == "Step 6 of 9: How natural"
    assert page.locator("#continuation").inner_text() == f"“Now put {WORDS[source]} in the holder.”"
    assert serious_violations(page) == []
    for selector in ("h1", "#continuation", ".scene", ".rating-points", "button[type=submit]"):
        inside(page, selector)
    assert page.locator(".rating-end").all_inner_texts() == ["Very unnatural", "Very natural"]
    # The keyboard alone: into the scale, arrows to 5; each point is logged as it is chosen,
    # so a reload shows 5 again; Enter sends it.
    page.locator("input[name=value][value='1']").focus()
    for _ in range(4):
        with page.expect_request(lambda r: "/events/" in r.url) as sent:
            page.keyboard.press("ArrowRight")
        assert sent.value.response().status == 200
    assert page.locator("input[name=value]:checked").get_attribute("value") == "5"
    page.reload()
    assert page.locator("input[name=value]:checked").get_attribute("value") == "5"
    page.locator("input[name=value]:checked").focus()
    page.keyboard.press("Enter")
    page.wait_for_url(re.compile(r"/attention/$"))
    rating = Rating.objects.get(participant=walker.participant)
    assert (rating.value, rating.source) == (5, source)
    # Back, and the page again: the participant stays at their step, nothing is stored twice.
    page.go_back()
    page.wait_for_url(re.compile(r"/attention/$"))
    page.goto(walker.url("rate"))
    page.wait_for_url(re.compile(r"/attention/$"))
    assert Rating.objects.count() == 1


@pytest.fixture
def phone(browser, live_server, transactional_db):
    """Open a browser context that behaves as a phone: small viewport, touch, mobile."""
    with browser_context(
        browser,
        timeout_ms=10_000,
        base_url=live_server.url,
        viewport={"width": 390, "height": 844},
        has_touch=True,
        is_mobile=True,
        device_scale_factor=3,
        bypass_csp=True,
    ) as context:
        yield context.new_page()


def tap(page, selector: str) -> None:
    element = page.locator(selector)
    element.scroll_into_view_if_needed()
    box = element.bounding_box()
    page.touchscreen.tap(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)


def test_a_participant_rates_by_touch_on_a_phone_with_the_rating_alone(phone, demo_study):
    page = phone
    walker = walker_at_rating(demo_study, SurveyItems.RATING)
    page.goto(walker.url("rate"))
    progress = " ".join(page.locator("[data-progress]").text_content().split())
    assert progress == "Step 4 of 7: How natural"
    assert serious_violations(page) == []
    no_sideways_scroll(page)
    # Seven points side by side, each big enough for a finger.
    boxes = [page.locator(".rating-point").nth(i).bounding_box() for i in range(7)]
    assert len({round(b["y"]) for b in boxes}) == 1
    assert all(b["width"] >= 40 and b["height"] >= 44 for b in boxes)
    tap(page, ".rating-point:has(input[value='2'])")
    assert page.locator("input[name=value]:checked").get_attribute("value") == "2"
    tap(page, "button[type=submit]")
    page.wait_for_url(re.compile(r"/attention/$"))
    assert Rating.objects.get(participant=walker.participant).value == 2
    assert not Participant.objects.get(pk=walker.participant.pk).answers.exists()


def test_a_researcher_sets_up_continuations_and_takes_a_runs_forms(page, login, demo_study):
    from tests.factories import ResearcherFactory

    researcher = ResearcherFactory()
    run = finished(
        demo_study, researcher, choices=run_choices(demo_study, human_missing={("m1", 1)})
    )
    login(researcher.username)
    page.set_viewport_size({"width": 1366, "height": 768})
    page.goto(f"/survey/{demo_study.slug}/settings/")
    page.click("text=Rating item")
    page.wait_for_url(re.compile(r"/rating/$"))
    assert serious_violations(page) == []
    page.check("input[name=items][value=both]")
    for source in ("rfs_tree", "rfs_indefinite", "human"):
        page.check(f"input[name=sources][value={source}]")
    page.click("button:has-text('Save the rating settings')")
    page.wait_for_selector("text=Rating settings saved.")

    cell = page.locator("#cell-m1-1")
    cell.locator("select[name=target]").select_option("tube-1")
    cell.locator("input[name=noun]").fill("tube")
    cell.locator("input[name=template]").fill("Now put it in the holder.")
    cell.locator("button:has-text('Save')").click()
    page.wait_for_selector("[role=alert]")
    assert "must hold {form} exactly once" in page.inner_text("[role=alert]")
    assert not Continuation.objects.exists()

    cell = page.locator("#cell-m1-1")
    cell.locator("input[name=noun]").fill("tube")
    cell.locator("input[name=template]").fill("Now put {form} in the holder.")
    cell.locator("button:has-text('Save')").click()
    page.wait_for_selector("text=Continuation of m1 prefix 1 saved.")
    # Another run chosen renames the button; the researcher's own run is taken.
    other = finished(demo_study, ResearcherFactory(), choices=[])
    page.reload()
    page.select_option("#rating-forms-run", str(other.pk))
    assert page.inner_text(".rating-forms-take button") == f"Take forms from run {other.pk}"
    page.select_option("#rating-forms-run", str(run.pk))
    page.click(f"button:has-text('Take forms from run {run.pk}')")
    page.wait_for_selector(f"text=forms taken from model run {run.pk}.")
    assert SourceForm.objects.filter(taken_from=f"model run {run.pk}").exists()
    offers = page.locator("#cell-m1-1 .offers").inner_text()
    assert "rfs_tree: “Now put that tube in the holder.”" in offers
    assert "rfs_indefinite: “Now put a tube in the holder.”" in offers
    assert "human: no form here: skipped in this cell" in offers
    assert serious_violations(page) == []


@pytest.fixture
def finished_run(transactional_db, researcher, _memoised_evaluations, tmp_path):
    """Return a finished run of a simulated study of the paper's size (its crowd is valid)."""
    from modeling.engine.io import read_linguistic, read_responses, write_engine_csvs
    from modeling.engine.simulate import simulate_study
    from modeling.imports import engine_data_import
    from modeling.services.runs import model_run_create

    simulated = simulate_study(n_annotators=1, annotator_noise=0.0, n_participants=158, seed=3)
    linguistic, responses = write_engine_csvs(simulated.linguistic, simulated.responses, tmp_path)
    study, _, _ = engine_data_import(
        slug="sim",
        linguistic=read_linguistic(linguistic),
        responses=read_responses(responses),
        create=True,
    )
    return model_run_create(study=study, user=researcher, bootstrap=200)


def test_a_researcher_sees_the_rating_analysis_in_the_report(page, login, researcher, finished_run):
    rate_everyone(finished_run.study)
    login(researcher.username)
    page.goto(f"/modeling/{finished_run.study.slug}/runs/{finished_run.pk}/")
    section = page.locator("#ratings")
    section.scroll_into_view_if_needed()
    assert "rfs_indefinite was rated more natural than rfs_tree" in section.inner_text()
    assert page.locator("#ratings-table tbody tr").count() == 2
    assert page.locator("#rating-pairs-table tbody tr").count() == 1
    assert serious_violations(page, "#ratings") == []
    assert ModelRun.objects.count() == 1
