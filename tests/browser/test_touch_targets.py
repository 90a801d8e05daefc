"""Touch check: on a 390 x 844 phone every hotspot is tapped at its centre and selects its object."""

import pytest

from survey.models import Participant
from survey.services.cells import cells_sync
from tests.browser.contexts import browser_context
from tests.survey.factories import SurveySettingsFactory, Walker

pytestmark = pytest.mark.django_db(transaction=True)

PHONE = {"width": 390, "height": 844}


@pytest.fixture
def phone(browser, live_server, transactional_db):
    """Open a browser context that behaves as a phone: small viewport, touch, mobile."""
    # Asking for the database first closes the page (once its taps are answered) before the
    # database is flushed.
    with browser_context(
        browser,
        timeout_ms=10_000,
        base_url=live_server.url,
        viewport=PHONE,
        has_touch=True,
        is_mobile=True,
        device_scale_factor=3,
        bypass_csp=True,
    ) as context:
        yield context.new_page()


def question_url(study) -> str:
    """Walk a participant to Q1 (one object, so each tap replaces the last) and return its URL."""
    SurveySettingsFactory(study=study, memorise_seconds=1)
    cells_sync(study=study)
    walker = Walker(study)
    assert walker.consent().status_code == 302
    Participant.objects.filter(pk=walker.participant.pk).update(question_order="q1-first")
    assert walker.memorise().status_code == 302
    assert walker.listen().status_code == 302
    return walker.url("question", "q1")


def checked(page) -> list[str]:
    return page.eval_on_selector_all(
        ".hotspot[aria-checked=true]", "nodes => nodes.map(node => node.dataset.object)"
    )


# Where a fingertip lands around the point aimed at: a 24 px target holds all of these.
FINGER = [(0, 0), (-10, 0), (10, 0), (0, -10), (0, 10)]


def tap_every_hotspot(page, study) -> dict[str, float]:
    """Tap each region at and around the centre of its box; return each region's smallest side."""
    sides = {}
    page.locator(".scene").scroll_into_view_if_needed()
    for obj in study.scene_objects.order_by("order"):
        box = page.locator(f".hotspot[data-object='{obj.slug}']").bounding_box()
        sides[obj.slug] = min(box["width"], box["height"])
        centre_x, centre_y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        assert 0 <= centre_y <= PHONE["height"], f"{obj.slug} is outside the viewport"
        # A region wider than a fingertip is aimed at its middle; a smaller one is hit around it.
        for dx, dy in FINGER if sides[obj.slug] < 28 else FINGER[:1]:
            x, y = centre_x + dx, centre_y + dy
            # What the browser finds at that point, without Chromium's own touch adjustment
            # (which snaps taps to nearby links, and which Safari on iOS does not do).
            found = page.evaluate(
                "([x, y]) => { const n = document.elementFromPoint(x, y);"
                " if (!n) return [null, null];"
                " return [n.classList.contains('hotspot') ? 'region' : n.localName,"
                " n.dataset.object || n.dataset.targetFor || null]; }",
                [x, y],
            )
            if found == ["region", found[1]] and found[1] not in (None, obj.slug):
                continue  # another region drawn at that point rightly takes the tap
            assert found[1] == obj.slug, (
                f"{dx:+d},{dy:+d} px from the centre of {obj.slug} "
                f"({sides[obj.slug]:.0f} px across) nothing of it is found, but {found}"
            )
            page.touchscreen.tap(x, y)
            assert checked(page) == [obj.slug], (
                f"a tap {dx:+d},{dy:+d} px from the centre of {obj.slug} "
                f"({sides[obj.slug]:.0f} px across) selected {checked(page)}"
            )
    return sides


def test_every_demo_hotspot_is_tappable_at_its_centre_on_a_phone(phone, demo_study):
    url = question_url(demo_study)
    phone.goto(url)
    sides = tap_every_hotspot(phone, demo_study)
    assert len(sides) == 8
    # The demo has regions smaller than a finger: the check is about them.
    assert min(sides.values()) < 24


def test_the_tap_targets_are_never_drawn(phone, demo_study):
    url = question_url(demo_study)
    phone.goto(url)
    targets = phone.locator(".hotspot-target")
    assert targets.count() == 8
    styles = targets.evaluate_all(
        "nodes => nodes.map(node => { const s = getComputedStyle(node);"
        " return [s.fill, s.stroke, node.getAttribute('r')]; })"
    )
    for fill, stroke, _ in styles:
        assert fill in ("transparent", "rgba(0, 0, 0, 0)") and stroke == "none"
    widened = [float(r) for *_, r in styles if float(r) > 0]
    assert widened, "no region of the demo got a wider target on a phone"
    # At 1280 px wide every demo region is large enough by itself.
    phone.set_viewport_size({"width": 1280, "height": 900})
    phone.wait_for_function(
        "() => [...document.querySelectorAll('.hotspot-target')].every(n => n.getAttribute('r') === '0')"
    )
