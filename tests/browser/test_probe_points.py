"""Probe points in Chromium: placed between words on the transcript, and the prefix a participant hears."""

import re

import pytest
from playwright.sync_api import expect

from studies.bundles import study_import
from studies.management.commands.seed_demo import DEMO_BUNDLE
from studies.media import probe
from studies.models import ProbePoint, Study, Word
from survey.models import Cell, Event, Participant
from survey.services.cells import cells_sync
from tests.browser.axe import serious_violations
from tests.factories import ResearcherFactory
from tests.studies.timed import timed_recording
from tests.survey.factories import SurveySettingsFactory

pytestmark = pytest.mark.django_db(transaction=True)

# The shared machine can be slow: the pages wait for the server's answers, not for a clock.
expect.set_options(timeout=20_000)

INSERT_IT = len("And insert it")


def sign_in(page):
    page.set_default_timeout(30_000)
    ResearcherFactory(username="builder")
    page.goto("/accounts/login/")
    page.fill("#id_username", "builder")
    page.fill("#id_password", "pw-for-tests")
    page.click("button[type=submit]")
    page.wait_for_url(lambda url: "/accounts/login/" not in url)


@pytest.mark.strict_csp
@pytest.mark.parametrize(("width", "height"), [(1366, 768), (390, 844)])
def test_place_a_probe_point_inside_an_utterance_by_mouse_and_by_keyboard(page, width, height):
    study = study_import(directory=DEMO_BUNDLE, slug="probes")  # a draft
    sign_in(page)
    page.set_viewport_size({"width": width, "height": height})
    page.goto("/studies/probes/probe-points/")
    m1 = page.locator("[data-probe-monologue=m1]")
    expect(m1.locator("[data-step-count]")).to_have_text("4")
    gap = m1.get_by_role("button", name="Probe point after “it” in utterance 2")
    expect(gap).to_have_attribute("aria-pressed", "false")
    gap.click()
    expect(gap).to_have_attribute("aria-pressed", "true")
    expect(m1.locator("[data-step-count]")).to_have_text("5")
    expect(page.locator("[data-live-status]")).to_have_text(
        "Probe point placed in utterance 2: 5 steps."
    )
    m1.locator("summary").click()
    expect(m1.locator("[data-step-list] li").nth(1)).to_contain_text("And insert it")
    utterance = study.monologues.get(slug="m1").utterances.get(order=2)
    assert list(ProbePoint.objects.values_list("utterance", "offset")) == [
        (utterance.pk, INSERT_IT)
    ]
    assert serious_violations(page) == []
    # The page stays within the screen's width: the transcript wraps between words.
    assert page.evaluate("document.documentElement.scrollWidth") <= width
    # By keyboard: the gap keeps the focus, and Enter removes the probe point again.
    gap.focus()
    page.keyboard.press("Enter")
    expect(gap).to_have_attribute("aria-pressed", "false")
    expect(m1.locator("[data-step-count]")).to_have_text("4")
    assert not ProbePoint.objects.exists()
    # A live study refuses, and says why; nothing is stored.
    Study.objects.filter(pk=study.pk).update(status=Study.LIVE)
    gap.click()
    expect(page.locator("[data-page-error]")).to_contain_text("while the study is live")
    expect(gap).to_have_attribute("aria-pressed", "false")
    assert not ProbePoint.objects.exists()


@pytest.mark.strict_csp
def test_a_participant_hears_exactly_the_prefix_that_ends_inside_an_utterance(page, demo_study):
    page.set_default_timeout(30_000)
    m1 = demo_study.monologues.get(slug="m1")
    ProbePoint.objects.create(utterance=m1.utterances.get(order=2), offset=INSERT_IT)
    timed_recording(m1)
    SurveySettingsFactory(study=demo_study, memorise_seconds=1)
    cells_sync(study=demo_study)
    Cell.objects.filter(study=demo_study).exclude(monologue__slug="m1", prefix=2).update(
        active=False
    )
    boundary = Word.objects.get(utterance__monologue=m1, utterance__order=2, char_end=INSERT_IT)
    served = []
    page.on(
        "response",
        lambda response: served.append(response) if "/listen/audio/" in response.url else None,
    )
    page.goto(f"/s/{demo_study.slug}/")
    page.get_by_role("button", name="I agree").click()
    page.wait_for_url(re.compile(r"/memorise/$"))
    page.wait_for_selector("[data-countdown]:enabled")
    page.click("[data-countdown]")
    page.wait_for_url(re.compile(r"/listen/$"))
    page.get_by_role("button", name="Play").click()
    page.wait_for_selector("[data-continue]:enabled", timeout=30_000)
    assert page.locator("[data-problem]").is_hidden()
    expect(page.locator("[data-player-progress]")).to_have_attribute("max", "1")
    # One file was fetched, the prefix's own, and it ends where the step's last word ends.
    urls = {response.url for response in served}
    assert len(urls) == 1 and urls.pop().endswith("/listen/audio/2/0.m4a")
    cell = Cell.objects.get(study=demo_study, monologue__slug="m1", prefix=2)
    assert probe(cell.media.path).duration == pytest.approx(boundary.end_seconds, abs=0.03)
    participant = Participant.objects.get()
    played = Event.objects.get(participant=participant, kind="ended")
    assert played.utterance == 2 and played.value == pytest.approx(boundary.end_seconds, abs=0.1)
    page.click("[data-continue]")
    page.wait_for_url(re.compile(r"/question/"))
