"""Every page the app serves works in Chromium under its Content-Security-Policy, unviolated."""

import re

import pytest
from playwright.sync_api import expect

from survey.models import SurveySettings
from tests.browser.test_survey_flow import answer_by_mouse, only_cell, the_scene

pytestmark = [pytest.mark.django_db(transaction=True), pytest.mark.strict_csp]

CSP = "Content Security Policy"
# The page's own report of each violation, besides the console message Chromium writes.
REPORT_VIOLATIONS = """
document.addEventListener("securitypolicyviolation", (e) => console.error(
  `Content Security Policy violation: ${e.violatedDirective} blocked ${e.blockedURI}`));
"""


@pytest.fixture
def violations(page):
    """Collect every CSP violation the page meets, as console messages."""
    found: list[str] = []
    page.add_init_script(REPORT_VIOLATIONS)
    page.on(
        "console",
        lambda message: CSP in message.text and found.append(f"{page.url}: {message.text}"),
    )
    page.goto("/accounts/login/")
    # The policy is in force in this browser context (Playwright does not bypass it here):
    # an inline script added to the page does not run, and is reported.
    ran = page.evaluate(
        """() => { const s = document.createElement("script");
        s.textContent = "window.inlineRan = true"; document.head.append(s);
        return window.inlineRan === true; }"""
    )
    assert ran is False
    page.goto("/accounts/login/")
    assert found, "the refused inline script should have been reported"
    found.clear()
    return found


def visit(page, url: str, ready: str) -> None:
    response = page.goto(url)
    assert response.status < 400, url
    page.wait_for_selector(ready)
    page.wait_for_load_state("networkidle")


def test_staff_pages_report_admin_and_api_docs_run_without_a_violation(
    page, login, violations, seeded_demo, tmp_path
):
    from modeling.reports.page import standalone_html

    slug = seeded_demo.slug
    run = seeded_demo.model_runs.get()
    login("researcher", "demo-researcher")
    pages = {
        "/": "[data-study]",
        f"/survey/{slug}/": "h1",
        f"/modeling/{slug}/": "h1",
        f"/modeling/{slug}/runs/{run.pk}/": "#accuracy-table",
        f"/annotate/{slug}/agreement/": "h1",
        f"/annotate/{slug}/manage/": "h1",
        "/admin/": "#content",
        f"/admin/studies/study/{seeded_demo.pk}/change/": ".hotspot-preview",
        "/admin/survey/participant/": "#result_list",
        "/api/docs/": ".swagger-ui .information-container",
    }
    for url, ready in pages.items():
        visit(page, url, ready)
    # The report's figures and script: the filter hides rows without reloading.
    page.goto(f"/modeling/{slug}/runs/{run.pk}/")
    for figure in page.locator("figure img").all():
        figure.scroll_into_view_if_needed()
        # Figures are drawn when first asked for (matplotlib): seconds on a busy machine.
        expect(figure).to_have_js_property("complete", True, timeout=30_000)
        assert figure.evaluate("image => image.naturalWidth") > 0
    total = page.locator("#predictions-table tbody tr:visible").count()
    page.select_option("select[name=monologue]", "m1")
    assert page.locator("#predictions-table tbody tr:visible").count() < total
    # A figure opened on its own, as "open image in new tab" does.
    page.goto(f"/modeling/{slug}/runs/{run.pk}/figures/accuracy.svg")
    page.wait_for_selector("svg")
    # Swagger UI lists the operations and expands one.
    page.goto("/api/docs/")
    page.click("#operations-engine-engine_observe button")
    page.wait_for_selector("#operations-engine-engine_observe .opblock-body")
    assert violations == []

    # The downloadable report, opened from disk, keeps its inline script and styles.
    report = tmp_path / "report.html"
    report.write_text(standalone_html(run))
    page.goto(report.as_uri())
    page.wait_for_selector("#predictions-table")
    total = page.locator("#predictions-table tbody tr:visible").count()
    page.select_option("select[name=monologue]", "m1")
    assert page.locator("#predictions-table tbody tr:visible").count() < total
    assert violations == []


def test_the_annotation_page_runs_without_a_violation(page, login, violations, seeded_demo):
    login("annotator1", "demo-annotator1")
    visit(page, f"/annotate/{seeded_demo.slug}/", "[data-monologue]")
    page.click("[data-monologue] a")
    page.wait_for_selector(".utterance-text")
    page.wait_for_load_state("networkidle")
    assert violations == []


def test_a_prolific_participant_runs_the_study_and_returns_without_a_violation(
    page, violations, demo_study
):
    from tests.survey.factories import SurveySettingsFactory

    SurveySettingsFactory(
        study=demo_study, memorise_seconds=1, audio_check=True, prolific_code_valid="CVALID1"
    )
    only_cell(demo_study, "m2", 1)
    page.route(
        re.compile(r"https://app\.prolific\.com/.*"),
        lambda route: route.fulfill(status=200, content_type="text/html", body="<h1>Prolific</h1>"),
    )
    page.goto(f"/s/{demo_study.slug}/?PROLIFIC_PID=csppid&STUDY_ID=s1&SESSION_ID=x1")
    page.get_by_role("button", name="I agree").click()
    page.wait_for_url(re.compile(r"/audio-check/$"))
    page.get_by_role("button", name="Play word").click()
    from survey.models import Participant

    word = Participant.objects.get().audio_check_word
    page.check(f"input[name=word][value={word}]")
    page.get_by_role("button", name="Continue").click()
    page.wait_for_url(re.compile(r"/memorise/$"))
    page.wait_for_selector("[data-countdown]:enabled")
    page.click("[data-countdown]")
    page.wait_for_url(re.compile(r"/listen/$"))
    page.get_by_role("button", name="Play").click()
    page.wait_for_selector("[data-continue]:enabled", timeout=30_000)
    page.click("[data-continue]")
    participant = Participant.objects.get()
    order = ("q1", "q2") if participant.question_order == "q1-first" else ("q2", "q1")
    for question in order:
        page.wait_for_url(re.compile(rf"/question/{question}/$"))
        answer_by_mouse(page, ["tube-1"])
    page.wait_for_url(re.compile(r"/attention/$"))
    page.click(the_scene(page))
    page.get_by_role("button", name="Continue").click()
    page.wait_for_url(re.compile(r"/about-you/$"))
    page.fill("input[name=age]", "34")
    page.check("input[name=gender][value=non-binary]")
    page.fill("input[name=native_language]", "German")
    # The answer's redirect leaves for the study's Prolific completion URL.
    page.get_by_role("button", name="Finish").click()
    page.wait_for_url("https://app.prolific.com/submissions/complete?cc=CVALID1")
    assert violations == []


def test_an_mturk_worker_submits_the_hit_without_a_violation(page, violations, demo_study):
    from tests.survey.factories import SurveySettingsFactory, Walker

    SurveySettingsFactory(study=demo_study, mturk_mode=SurveySettings.MTurkMode.SANDBOX)
    walker = Walker(demo_study)
    walker.complete("?workerId=W1&assignmentId=A1&hitId=H1")
    submitted = []
    page.route(
        "https://workersandbox.mturk.com/**",
        lambda route: (
            submitted.append(route.request.post_data)
            or route.fulfill(status=200, content_type="text/html", body="<h1>MTurk</h1>")
        ),
    )
    page.goto(walker.url("finish"))
    page.get_by_role("button", name="Submit the HIT").click()
    page.wait_for_url("https://workersandbox.mturk.com/mturk/externalSubmit")
    assert submitted and "assignmentId=A1" in submitted[0]
    assert violations == []
