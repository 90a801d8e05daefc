"""The headphone screening in Chromium: calibration and both tests, passed and failed, on a
laptop (1366 x 768) and a phone, with axe-core. Its sounds play in real time (4 s a trial), so
each test hears as few trials as what it checks needs; benchmarks/headphone_screen.py times the
whole screening."""

import re

import pytest

from survey.models import Participant, ScreenTrial, State
from survey.selectors.participants import participant_by_token
from survey.services.cells import survey_settings_update
from survey.signatures import token_unsign
from tests.browser.axe import violations
from tests.browser.test_survey_flow import only_cell
from tests.survey.factories import SurveySettingsFactory, prolific_codes

pytestmark = pytest.mark.django_db(transaction=True)

LAPTOP = {"width": 1366, "height": 768}
PHONE = {"width": 375, "height": 740}
PROLIFIC = "?PROLIFIC_PID=hppid&STUDY_ID=s1&SESSION_ID=x1"


def screened(study, headphone_screen: str = "both", **fields) -> None:
    SurveySettingsFactory(study=study, memorise_seconds=1)
    survey_settings_update(study=study, headphone_screen=headphone_screen, **fields)
    only_cell(study, "m2", 1)


def participant_of(page) -> Participant:
    slug, token = re.search(r"/s/([^/]+)/p/([^/]+)/", page.url).groups()
    return participant_by_token(slug=slug, token=token_unsign(token, slug=slug))


def fits(page) -> None:
    """Assert the page fits its viewport: no scrolling either way, the answers in view."""
    size = page.viewport_size
    width, height = page.evaluate(
        "() => [document.documentElement.scrollWidth, document.documentElement.scrollHeight]"
    )
    assert width <= size["width"] and height <= size["height"], (width, height, size)


def check(page, progress: str) -> None:
    line = " ".join(page.locator("[data-progress]").text_content().split())
    assert line == progress
    fits(page)
    assert violations(page) == []


def calibrate(page, progress: str) -> None:
    page.wait_for_url(re.compile(r"/calibration/$"))
    check(page, progress)
    assert page.locator("[data-continue]").is_disabled()
    page.get_by_role("button", name="Play sound").click()
    page.wait_for_selector("[data-continue]:enabled")
    assert page.locator("[data-play-sound]").get_attribute("aria-pressed") == "true"
    page.get_by_role("button", name="The level is comfortable: continue").click()


def take_test(
    page, *, wrong: int = 0, progress: str = "", think: float = 0.0, double: bool = False
) -> None:
    """Hear and answer one test's six trials in the page, the first `wrong` ones wrongly.

    With double, every answer is a double click: each is stored once all the same.
    """
    page.wait_for_url(re.compile(r"/headphones/$"))
    for i in range(6):
        page.wait_for_selector(f"[data-trial]:text('Trial {i + 1} of 6')")
        if i == 0 and progress:
            check(page, progress)
        participant = participant_of(page)
        trial = (
            ScreenTrial.objects.filter(participant=participant, answer__isnull=True)
            .select_related("stimulus")
            .order_by("screen", "position")
            .first()
        )
        assert trial.position == i + 1
        assert page.locator("[data-answer]:enabled").count() == 0  # not before the sounds
        page.get_by_role("button", name="Play", exact=True).click()
        page.wait_for_selector("[data-answer]:enabled", timeout=20_000)
        if think:
            page.wait_for_timeout(think * 1000)
        right = trial.stimulus.answer
        given = right if i >= wrong else right % 3 + 1
        if double:
            page.dblclick(f"[data-answer][value='{given}']")
        else:
            page.click(f"[data-answer][value='{given}']")
        if i < 5:
            page.wait_for_selector(f"[data-trial]:text('Trial {i + 2} of 6')")
            answered = ScreenTrial.objects.filter(participant=participant, screen=trial.screen)
            assert answered.filter(answer__isnull=False).count() == i + 1


def test_calibration_and_both_tests_passed_on_a_laptop_then_a_phone(page, demo_study):
    """The antiphase test on a laptop, then the Huggins test on a phone: each page fits both."""
    screened(demo_study)
    page.set_viewport_size(LAPTOP)
    page.goto(f"/s/{demo_study.slug}/")
    page.get_by_role("button", name="I agree").click()
    calibrate(page, "Step 2 of 11: Sound level")
    take_test(page, wrong=1, progress="Step 3 of 11: Headphone check", double=True)
    page.set_viewport_size(PHONE)
    take_test(page, wrong=1, progress="Step 4 of 11: Headphone check")
    page.wait_for_url(re.compile(r"/memorise/$"))
    participant = Participant.objects.get()
    assert participant.state == State.MEMORISE and participant.cell is not None
    assert participant.screen_trials.filter(answer__isnull=False).count() == 12
    # Back and reload never reopen a test that is over.
    page.go_back()
    page.wait_for_url(re.compile(r"/memorise/$"))


def test_laptop_huggins_failed_ends_before_the_study(page, demo_study):
    screened(demo_study, headphone_screen="huggins")
    page.set_viewport_size(LAPTOP)
    page.goto(f"/s/{demo_study.slug}/")
    page.get_by_role("button", name="I agree").click()
    calibrate(page, "Step 2 of 10: Sound level")
    take_test(page, wrong=2, progress="Step 3 of 10: Headphone check")
    page.wait_for_url(re.compile(r"/screened-out/$"))
    check(page, "Step 10 of 10: Done")
    participant = Participant.objects.get()
    assert participant.state == State.SCREENED_OUT and participant.cell is None
    assert not participant.screen_trials.filter(screen="antiphase").exists()
    code = page.locator("[data-completion-code]").inner_text()
    assert code == participant.completion_code
    page.reload()
    assert page.url.endswith("/screened-out/")


@pytest.mark.strict_csp  # the pages' own scripts, under the app's Content-Security-Policy
def test_phone_antiphase_failed_goes_back_to_prolific_with_the_screen_out_code(page, demo_study):
    prolific_codes(demo_study, prolific_code_screened_out="CSCREEN1")
    screened(demo_study)
    page.set_viewport_size(PHONE)
    page.goto(f"/s/{demo_study.slug}/{PROLIFIC}")
    page.get_by_role("button", name="I agree").click()
    calibrate(page, "Step 2 of 11: Sound level")
    take_test(page, wrong=3)
    page.wait_for_url(re.compile(r"/screened-out/$"))
    check(page, "Step 11 of 11: Done")
    assert page.locator("[data-prolific]").get_attribute("href").endswith("cc=CSCREEN1")
    participant = Participant.objects.get()
    assert participant.state == State.SCREENED_OUT
    assert not participant.screen_trials.filter(screen="huggins").exists()
