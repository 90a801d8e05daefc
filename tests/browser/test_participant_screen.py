"""The participant pages at common screen sizes: fold, step k of n, reload and axe-core."""

import re

import pytest
from django.core.files.base import ContentFile

from survey.models import Event, Participant
from tests.browser.test_survey_flow import only_cell
from tests.survey.factories import SurveySettingsFactory, Walker

pytestmark = pytest.mark.django_db(transaction=True)

# Laptops (the two the issue names and the smallest common one) and a phone.
SCREENS = [(1366, 768), (1280, 800), (1280, 720), (390, 844)]


def inside(page, selector: str) -> None:
    """Assert that the element is wholly inside the viewport, without any scrolling."""
    assert page.evaluate("() => [window.scrollX, window.scrollY]") == [0, 0]
    box = page.locator(selector).first.bounding_box()
    size = page.viewport_size
    assert box is not None, f"{selector} is not shown"
    assert box["x"] >= 0 and box["y"] >= 0, f"{selector} starts outside the viewport: {box}"
    right, bottom = box["x"] + box["width"], box["y"] + box["height"]
    assert right <= size["width"] + 0.5 and bottom <= size["height"] + 0.5, (
        f"{selector} ends at {right:.0f} x {bottom:.0f}, outside {size['width']} x {size['height']}"
    )


def walker_at(study, step: str, cell=("m1", 2), **settings) -> Walker:
    """Return a walker whose participant has reached step (memorise, listen or question)."""
    SurveySettingsFactory(study=study, memorise_seconds=1, **settings)
    only_cell(study, *cell)
    walker = Walker(study)
    assert walker.consent().status_code == 302
    Participant.objects.filter(pk=walker.participant.pk).update(question_order="q1-first")
    if step in ("listen", "question"):
        assert walker.memorise().status_code == 302
    if step == "question":
        assert walker.listen().status_code == 302
    return walker


@pytest.mark.parametrize(("width", "height"), SCREENS)
def test_scene_and_its_controls_fit_one_screen(page, demo_study, width, height):
    page.set_viewport_size({"width": width, "height": height})
    walker = walker_at(demo_study, "question", none_option=True)
    page.goto(walker.url("question", "q1"))
    for selector in (".scene", "[data-selection]", "[data-submit]", "[data-none]", "h1"):
        inside(page, selector)
    page.click(".hotspot[data-object='box']")
    assert page.locator("[data-selection]").inner_text() == "Chosen: Box."
    inside(page, "[data-selection]")

    walker2 = walker_at(demo_study, "listen")
    page.context.clear_cookies()
    page.goto(walker2.url("listen"))
    for selector in (".scene", "[data-play]", "[data-continue]", "[data-player-status]", "h1"):
        inside(page, selector)

    walker3 = walker_at(demo_study, "memorise")
    page.goto(walker3.url("memorise"))
    for selector in (".scene", "[data-countdown]", "h1"):
        inside(page, selector)


def checked(page) -> list[str]:
    return page.eval_on_selector_all(
        ".hotspot[aria-checked=true]", "nodes => nodes.map(node => node.dataset.object)"
    )


def click_logged(page, selector: str) -> None:
    """Click and wait until the server has stored it: the click is sent at once, not batched."""
    # Batched events wait a second; a click must leave sooner than that.
    with page.expect_request(lambda r: "/events/" in r.url, timeout=900) as sent:
        page.click(selector)
    assert sent.value.response().status == 200


def test_a_reload_keeps_what_was_chosen_until_it_is_submitted(page, demo_study):
    walker = walker_at(demo_study, "question", none_option=True)
    page.goto(walker.url("question", "q1"))
    click_logged(page, ".hotspot[data-object='tube-1']")
    click_logged(page, ".hotspot[data-object='box']")
    page.reload()
    assert checked(page) == ["box"]
    assert page.locator("[data-selection]").inner_text() == "Chosen: Box."
    assert page.locator("[data-submit]").is_enabled()
    # The keyboard starts on the chosen object of the radio group.
    assert page.locator(".hotspot[tabindex='0']").get_attribute("data-object") == "box"
    page.click("[data-submit]")

    page.wait_for_url(re.compile(r"/question/q2/$"))
    assert checked(page) == [] and page.locator("[data-submit]").is_disabled()
    click_logged(page, ".hotspot[data-object='tube-1']")
    click_logged(page, ".hotspot[data-object='connection']")
    page.reload()
    assert checked(page) == ["tube-1", "connection"]
    assert (
        page.locator("[data-selection]").inner_text() == "Chosen: Tube 1, Yellow-green connection."
    )
    click_logged(page, "[data-none]")
    page.reload()
    assert checked(page) == [] and page.locator("[data-none]").is_checked()
    assert page.locator("[data-selection]").inner_text() == "Chosen: none of these."
    click_logged(page, ".hotspot[data-object='learner']")
    page.reload()
    assert checked(page) == ["learner"] and not page.locator("[data-none]").is_checked()
    page.click("[data-submit]")
    page.wait_for_url(re.compile(r"/attention/$"))
    answers = {a.question: (a.chosen, a.none_chosen) for a in walker.refresh().answers.all()}
    assert answers == {"q1": (["box"], False), "q2": (["learner"], False)}


def post_play(page) -> int:
    """Post a play event from the page as a tampered page would; return the status."""
    return page.evaluate(
        """async () => {
          const url = document.querySelector("[data-player]").dataset.eventsUrl;
          const token = document.querySelector("input[name=csrfmiddlewaretoken]").value;
          const response = await fetch(url, {method: "POST", headers: {
            "Content-Type": "application/json", "X-CSRFToken": token},
            body: JSON.stringify({events: [{kind: "play", t: 1, utterance: 1}]})});
          return response.status;
        }"""
    )


def test_no_replay_holds_after_a_reload(page, demo_study):
    walker = walker_at(demo_study, "listen", cell=("m2", 1), replay_policy="none")
    page.goto(walker.url("listen"))
    audio_url = page.evaluate(
        "JSON.parse(document.getElementById('survey-audio').textContent)[0].url"
    )
    page.get_by_role("button", name="Play").click()
    page.wait_for_selector("[data-continue]:enabled", timeout=30_000)
    assert page.locator("[data-play]").is_hidden()
    page.reload()
    assert page.locator("[data-player-status]").inner_text() == "You have heard this recording."
    assert page.locator("[data-play]").count() == 0
    assert page.locator("[data-continue]").is_enabled()
    # The server refuses what the page no longer offers: the play, and the recording itself.
    assert post_play(page) == 400
    assert page.evaluate("url => fetch(url).then(r => r.status)", audio_url) == 403
    plays = Event.objects.filter(participant=walker.participant, kind="play").count()
    assert plays == 1
    page.click("[data-continue]")
    page.wait_for_url(re.compile(r"/question/"))


def test_a_reload_mid_way_plays_the_rest_only(page, demo_study):
    walker = walker_at(demo_study, "listen", replay_policy="none")
    page.goto(walker.url("listen"))

    def first_end(request) -> bool:
        return "/events/" in request.url and '"ended"' in (request.post_data or "")

    # The first part's end is stored as it happens; then the participant reloads.
    with page.expect_request(first_end, timeout=30_000) as sent:
        page.get_by_role("button", name="Play").click()
    assert sent.value.response().status == 200
    page.reload()
    assert page.locator("[data-play]").inner_text() == "Play the rest"
    assert page.locator("[data-continue]").is_disabled()
    page.get_by_role("button", name="Play the rest").click()
    page.wait_for_selector("[data-continue]:enabled", timeout=30_000)
    kinds = list(
        Event.objects.filter(participant=walker.participant, kind__in=["play", "ended"])
        .order_by("server_at", "pk")
        .values_list("kind", "utterance")
    )
    # Part 1 once, then part 2: started once before and once after the reload.
    assert kinds[:2] == [("play", 1), ("ended", 1)]
    assert kinds[-2:] == [("play", 2), ("ended", 2)]
    assert ("play", 1) not in kinds[2:]


def big_scene(study, width: int, height: int) -> None:
    """Give the study a scene picture larger than the screen (the hotspots are normalised)."""
    svg = (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}">'
        f'<rect width="{width}" height="{height}" fill="#cde"/></svg>'
    )
    scene = study.scene
    scene.image.save("big.svg", ContentFile(svg.encode()), save=False)
    scene.width, scene.height = width, height
    scene.save()


@pytest.mark.parametrize(("width", "height"), [(1280, 720), (390, 844)])
@pytest.mark.parametrize(("scene_width", "scene_height"), [(1600, 1000), (1200, 1200)])
def test_a_scene_larger_than_the_screen_shrinks_to_fit_with_its_hotspots(
    page, demo_study, width, height, scene_width, scene_height
):
    big_scene(demo_study, scene_width, scene_height)
    page.set_viewport_size({"width": width, "height": height})
    walker = walker_at(demo_study, "question")
    page.goto(walker.url("question", "q1"))
    for selector in (".scene", "[data-selection]", "[data-submit]"):
        inside(page, selector)
    picture = page.locator(".scene img").bounding_box()
    overlay = page.locator(".scene-overlay").bounding_box()
    # The hotspots lie on the picture only if the overlay covers exactly the picture.
    for key in ("x", "y", "width", "height"):
        assert overlay[key] == pytest.approx(picture[key], abs=1), (key, overlay, picture)
    assert picture["width"] / picture["height"] == pytest.approx(scene_width / scene_height, 0.01)


def test_a_click_the_network_lost_is_sent_again(page, demo_study):
    walker = walker_at(demo_study, "question")
    page.goto(walker.url("question", "q1"))
    lost = []

    def first_fails(route):
        if not lost:
            lost.append(route.request.post_data)
            route.abort()
        else:
            route.continue_()

    page.route(re.compile(r".*/events/$"), first_fails)
    with page.expect_response(re.compile(r".*/events/$"), timeout=5_000) as stored:
        page.click(".hotspot[data-object='tube-2']")
    assert stored.value.status == 200 and '"tube-2"' in lost[0]
    page.reload()
    assert checked(page) == ["tube-2"]
    selects = Event.objects.filter(participant=walker.participant, kind="select")
    assert list(selects.values_list("object_slug", flat=True)) == ["tube-2"]
