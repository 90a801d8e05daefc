"""A participant watches a video prefix: no seeking, the replay policy, the failure exit, one screen."""

import re

import pytest

from studies.models import ProbePoint
from survey.models import Event, Participant, State
from tests.browser.test_participant_screen import SCREENS, inside
from tests.browser.test_survey_flow import check_step, only_cell, to_listen
from tests.studies.timed import timed_recording
from tests.survey.factories import SurveySettingsFactory
from tests.survey.test_prefix_renditions import INSERT_IT, webm_video

pytestmark = pytest.mark.django_db(transaction=True)


@pytest.fixture
def video_study(demo_study):
    """Return the demo whose m1 is a timed video recording, its prefix 2 cut inside utterance 2."""
    m1 = demo_study.monologues.get(slug="m1")
    ProbePoint.objects.create(utterance=m1.utterances.get(order=2), offset=INSERT_IT)
    timed_recording(m1, video=webm_video)
    return demo_study


def test_a_participant_watches_the_video_prefix_without_seeking_and_once_again(page, video_study):
    page.set_default_timeout(30_000)  # the prefix is cut into H.264 on a shared machine
    SurveySettingsFactory(study=video_study, memorise_seconds=1, replay_policy="once")
    only_cell(video_study, "m1", 2)
    to_listen(page, video_study)
    assert page.locator("h1").inner_text() == "Watch and listen"
    # The video takes the scene's place, without controls a participant could seek with.
    assert page.locator(".scene").count() == 0
    video = page.locator("[data-video]")
    assert video.get_attribute("controls") is None
    assert video.get_attribute("playsinline") is not None
    check_step(page, "Step 3 of 8: Listen")
    page.get_by_role("button", name="Play").click()
    page.wait_for_selector("[data-play]:enabled", timeout=30_000)
    assert page.locator("[data-play]").inner_text() == "Play again"
    assert page.locator("[data-continue]").is_enabled()
    assert page.locator("[data-problem]").is_hidden()
    state = page.evaluate(
        "() => { const v = document.querySelector('[data-video]');"
        " return {ended: v.ended, width: v.videoWidth, src: v.currentSrc}; }"
    )
    assert state["ended"] and state["width"] == 64 and state["src"].endswith("/2/0.mp4")
    # Nothing to seek with, nor any range a seek could reach: the file is served whole.
    assert page.evaluate(
        "() => { const s = document.querySelector('[data-video]').seekable;"
        " return s.length === 0 || s.end(s.length - 1) === 0; }"
    )
    assert page.locator("[data-video]").evaluate("v => v.controls") is False
    # The one replay the policy allows, then no more.
    page.click("[data-play]")
    page.wait_for_selector("[data-player-status]:has-text('Finished.')", timeout=30_000)
    assert page.locator("[data-play]").is_hidden()
    assert page.locator("[data-video]").count() == 1
    participant = Participant.objects.get()
    page.click("[data-continue]")
    page.wait_for_url(re.compile(r"/question/"))
    kinds = list(Event.objects.filter(participant=participant).values_list("kind", "utterance"))
    assert kinds.count(("play", 2)) == 2 and kinds.count(("ended", 2)) == 2
    assert ("error", 2) not in kinds
    # The question steps are the scene's, as after a recording heard.
    assert page.locator(".scene").count() == 1 and page.locator("[data-video]").count() == 0


def test_a_video_that_cannot_play_offers_a_retry_then_the_way_out(page, video_study):
    page.set_default_timeout(30_000)
    SurveySettingsFactory(study=video_study, memorise_seconds=1)
    only_cell(video_study, "m1", 2)
    page.route(re.compile(r".*\.mp4(\?.*)?$"), lambda route: route.abort())
    to_listen(page, video_study)
    page.get_by_role("button", name="Play").click()
    page.wait_for_selector("[data-problem]:visible")
    assert page.locator("[data-continue]").is_disabled()
    page.get_by_role("button", name="Try again").click()
    page.wait_for_selector("[data-problem-exit]:visible")
    # Each attempt had its own video element: one is on the page.
    assert page.locator("[data-video]").count() == 1
    page.get_by_role("button", name="The recording does not play: end the study").click()
    page.wait_for_url(re.compile(r"/ended/$"))
    participant = Participant.objects.get()
    assert participant.state == State.TECHNICAL_PROBLEM
    kinds = list(Event.objects.filter(participant=participant).values_list("kind", "utterance"))
    assert kinds == [("play", 2), ("error", 2), ("play", 2), ("error", 2), ("technical", 2)]


@pytest.mark.parametrize(("width", "height"), SCREENS)
def test_the_video_and_its_controls_fit_one_screen(page, video_study, width, height):
    page.set_default_timeout(30_000)
    page.set_viewport_size({"width": width, "height": height})
    SurveySettingsFactory(study=video_study, memorise_seconds=1)
    only_cell(video_study, "m1", 2)
    to_listen(page, video_study)
    for selector in (
        "[data-video]",
        "[data-play]",
        "[data-continue]",
        "[data-player-status]",
        "h1",
    ):
        inside(page, selector)
    page.get_by_role("button", name="Play").click()
    page.wait_for_selector("[data-continue]:enabled", timeout=30_000)
    # Once loaded the video keeps its own proportions (64 x 48) within its box.
    for selector in ("[data-video]", "[data-continue]", "h1"):
        inside(page, selector)
    box = page.locator("[data-video]").bounding_box()
    assert box["width"] >= min(300, width - 40)
