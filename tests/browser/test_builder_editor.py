"""The hotspot editor in Chromium: draw by clicks and by drag, drag a vertex, undo, keys, delete."""

import io
import time

import pytest
from PIL import Image
from playwright.sync_api import expect

from studies.models import SceneObject
from studies.palette import OBJECT_COLOURS
from tests.browser.axe import serious_violations
from tests.browser.routes import FirstRequestHeld
from tests.factories import (
    SQUARE,
    ResearcherFactory,
    SceneFactory,
    SceneObjectFactory,
    StudyFactory,
)

pytestmark = pytest.mark.strict_csp


def handle_width(page) -> float:
    """Return the on-screen width of the selected shape's first vertex handle.

    Read in one step in the page: the editor draws its handles again after every change (a
    save's answer included), so a handle found by one call may be gone by the next.
    """
    page.wait_for_selector("[data-testid=vertex-0]")
    return page.evaluate(
        "() => document.querySelector('[data-testid=vertex-0]').getBoundingClientRect().width"
    )


@pytest.fixture
def study(transactional_db):
    study = StudyFactory(slug="shelf")
    SceneFactory(study=study)  # 400 x 300
    SceneObjectFactory(study=study, slug="box", label="Box", order=1, polygon=SQUARE)
    SceneObjectFactory(study=study, slug="cup", label="Cup", order=2, polygon=[])
    SceneObjectFactory(study=study, slug="lamp", label="Lamp", order=3, polygon=[])
    return study


def polygon_of(slug):
    return SceneObject.objects.get(slug=slug).polygon


def wait_for_polygon(page, slug, check, timeout=8.0):
    """Poll the database until the stored polygon of slug passes check; return it."""
    deadline = time.monotonic() + timeout
    while True:
        polygon = polygon_of(slug)
        if check(polygon):
            return polygon
        if time.monotonic() > deadline:
            status = page.get_by_test_id("save-status").text_content()
            raise AssertionError(f"{slug} is stored as {polygon}; the page says {status!r}")
        page.wait_for_timeout(100)


def close(polygon, expected, tolerance=0.01):
    return len(polygon) == len(expected) and all(
        abs(a - b) <= tolerance
        for p, q in zip(polygon, expected, strict=True)
        for a, b in zip(p, q, strict=True)
    )


def at(page, x, y):
    box = page.get_by_test_id("editor-canvas").bounding_box()
    return box["x"] + x * box["width"], box["y"] + y * box["height"]


def test_draw_edit_undo_nudge_and_delete_hotspots(page, login, study):
    page.set_default_timeout(30_000)  # the first page of a session also collects static files
    researcher = ResearcherFactory()
    login(researcher.username)
    page.goto(f"/studies/{study.slug}/objects/")
    canvas = page.get_by_test_id("editor-canvas")
    canvas.wait_for()

    # A polygon by clicks, closed by a click on its first vertex.
    page.get_by_test_id("select-object-cup").click()
    page.get_by_test_id("mode-polygon").click()
    triangle = [[0.5, 0.5], [0.7, 0.5], [0.6, 0.7]]
    for x, y in triangle:
        page.mouse.click(*at(page, x, y))
    page.get_by_test_id("first-vertex").click()
    wait_for_polygon(page, "cup", lambda p: close(p, triangle))
    assert page.get_by_test_id("hotspot-cup").count() == 1
    # The "no hotspot" badge follows the save.
    cup_row = page.get_by_test_id("object-cup")
    expect(cup_row.locator("[data-no-hotspot]")).to_be_hidden()
    expect(page.get_by_test_id("object-lamp").locator("[data-no-hotspot]")).to_be_visible()

    # A rectangle by dragging a box.
    page.get_by_test_id("select-object-lamp").click()
    page.get_by_test_id("mode-rect").click()
    page.mouse.move(*at(page, 0.75, 0.1))
    page.mouse.down()
    page.mouse.move(*at(page, 0.85, 0.2), steps=4)
    page.mouse.move(*at(page, 0.95, 0.3), steps=4)
    page.mouse.up()
    rectangle = [[0.75, 0.1], [0.95, 0.1], [0.95, 0.3], [0.75, 0.3]]
    wait_for_polygon(page, "lamp", lambda p: close(p, rectangle))

    # Drag a vertex of the box.
    page.get_by_test_id("select-object-box").click()
    page.mouse.move(*at(page, 0.1, 0.1))
    page.mouse.down()
    page.mouse.move(*at(page, 0.13, 0.07), steps=3)
    page.mouse.move(*at(page, 0.05, 0.05), steps=3)
    page.mouse.up()
    dragged = [[0.05, 0.05], *SQUARE[1:]]
    wait_for_polygon(page, "box", lambda p: close(p, dragged))

    # Undo puts the vertex back, redo moves it again; both are saved.
    page.get_by_test_id("undo").click()
    wait_for_polygon(page, "box", lambda p: close(p, SQUARE, 1e-6))
    page.keyboard.press("Control+Shift+Z")
    wait_for_polygon(page, "box", lambda p: close(p, dragged))
    page.keyboard.press("Control+z")
    wait_for_polygon(page, "box", lambda p: close(p, SQUARE, 1e-6))

    # Keyboard: Tab from the canvas to the first vertex, then Shift+Arrow nudges it 10 px.
    canvas.focus()
    page.keyboard.press("Tab")
    assert page.evaluate("document.activeElement.dataset.testid") == "vertex-0"
    page.keyboard.press("Shift+ArrowRight")
    nudged = wait_for_polygon(page, "box", lambda p: p[0][0] > 0.1 + 1e-6)
    width = canvas.bounding_box()["width"]
    assert nudged[0][0] == pytest.approx(0.1 + 10 / width, abs=1e-4)
    assert nudged[0][1] == pytest.approx(0.1, abs=1e-6)
    # The arrow keys move the whole selected polygon when no vertex is chosen.
    page.keyboard.press("ArrowDown")
    wait_for_polygon(page, "box", lambda p: p[0][1] > 0.1 + 1e-6 and p[1][1] == pytest.approx(0.1))

    # Delete a vertex with the Delete key; the hotspot keeps at least three.
    page.get_by_test_id("vertex-3").focus()
    page.keyboard.press("Delete")
    wait_for_polygon(page, "box", lambda p: len(p) == 3)
    page.get_by_test_id("vertex-2").focus()
    page.keyboard.press("Delete")
    assert "at least 3 vertices" in page.get_by_test_id("save-status").text_content()
    assert len(polygon_of("box")) == 3

    # Insert a vertex on an edge with Ctrl-click, then delete the whole polygon.
    page.keyboard.down("Control")
    page.mouse.click(*at(page, 0.2, 0.1))
    page.keyboard.up("Control")
    wait_for_polygon(page, "box", lambda p: len(p) == 4)
    page.get_by_test_id("select-object-lamp").click()
    page.get_by_test_id("delete-polygon").click()
    wait_for_polygon(page, "lamp", lambda p: p == [])
    # The row is stored before the answer reaches the page, which then says so.
    expect(page.get_by_test_id("save-status")).to_have_attribute("data-state", "saved")


def test_typed_polygon_zoom_and_warnings(page, login, study):
    page.set_default_timeout(30_000)
    login(ResearcherFactory().username)
    page.goto(f"/studies/{study.slug}/objects/")
    page.get_by_test_id("select-object-cup").click()
    page.get_by_text("Type coordinates instead of pointing").click()
    page.get_by_test_id("typed-polygon").fill("15, 15; 25, 15; 25, 25")
    page.get_by_test_id("set-polygon").click()
    wait_for_polygon(
        page, "cup", lambda p: close(p, [[0.15, 0.15], [0.25, 0.15], [0.25, 0.25]], 1e-6)
    )
    warnings = page.get_by_test_id("hotspot-warnings")
    warnings.get_by_text("Box and Cup overlap").wait_for()

    # A typed point with a mistake is refused with its reason, nothing saved.
    page.get_by_test_id("select-object-lamp").click()
    page.get_by_test_id("typed-point").fill("120, 5")
    page.get_by_test_id("add-point").click()
    assert "outside the image" in page.get_by_test_id("save-status").text_content()
    for point in ("80, 80", "90, 80", "85, 90"):
        page.get_by_test_id("typed-point").fill(point)
        page.get_by_test_id("typed-point").press("Enter")
    page.get_by_test_id("finish-polygon").click()
    wait_for_polygon(page, "lamp", lambda p: close(p, [[0.8, 0.8], [0.9, 0.8], [0.85, 0.9]], 1e-6))

    # Zoom keeps the handles the same size on screen.
    page.get_by_test_id("select-object-box").click()
    before = handle_width(page)
    page.get_by_test_id("zoom-in").click()
    page.get_by_test_id("zoom-in").click()
    assert page.get_by_test_id("zoom-level").text_content() == "2\u00d7"
    after = handle_width(page)
    assert after == pytest.approx(before, abs=1.5)
    assert page.get_by_test_id("editor-canvas").bounding_box()["width"] > 1.5 * 400


def test_edits_made_while_a_save_is_answered_are_stored_in_the_order_made(page, login, study):
    page.set_default_timeout(30_000)
    login(ResearcherFactory().username)
    page.goto(f"/studies/{study.slug}/objects/")
    page.get_by_test_id("editor-canvas").wait_for()
    save = FirstRequestHeld(page, "**/objects/*/polygon/")
    page.get_by_test_id("select-object-box").click()
    page.get_by_test_id("editor-canvas").focus()
    page.keyboard.press("Shift+ArrowRight")  # the whole square, 10 px right
    save.wait()
    page.keyboard.press("Shift+ArrowDown")  # and 10 px down, while the first save is held
    page.wait_for_timeout(300)
    assert len(save.sent) == 1, "a second save left before the first was answered"

    save.release()
    expect(page.get_by_test_id("save-status")).to_have_attribute("data-state", "saved")
    expect(page.get_by_test_id("save-status")).to_have_text("Saved Box.")
    assert len(save.sent) == 2
    stored = polygon_of("box")
    assert stored == save.sent[-1].post_data_json["polygon"]
    assert stored[0][0] > SQUARE[0][0] and stored[0][1] > SQUARE[0][1]


@pytest.fixture
def bare_study(transactional_db):
    study = StudyFactory(slug="bare")
    SceneFactory(study=study)
    return study


def share_of_colour(locator, colour: str) -> float:
    """Return the share of the element's pixels on screen that show colour (#rrggbb)."""
    image = Image.open(io.BytesIO(locator.screenshot())).convert("RGB")
    target = tuple(int(colour[i : i + 2], 16) for i in (1, 3, 5))
    pixels = [image.getpixel((x, y)) for x in range(image.width) for y in range(image.height)]
    near = [p for p in pixels if max(abs(a - b) for a, b in zip(p, target, strict=True)) <= 12]
    return len(near) / len(pixels)


def add_object(page, slug: str, label: str) -> None:
    page.get_by_test_id("new-label").fill(label)
    page.get_by_test_id("new-slug").fill(slug)
    page.get_by_test_id("new-object").click()
    expect(page.get_by_test_id(f"object-{slug}")).to_be_visible()


def test_new_objects_get_distinct_palette_colours_shown_as_swatches(page, login, bare_study):
    page.set_default_timeout(30_000)
    login(ResearcherFactory().username)
    page.goto(f"/studies/{bare_study.slug}/objects/")
    chooser = page.get_by_test_id("new-colour")
    offered = chooser.input_value()
    assert offered in OBJECT_COLOURS
    # The colour chooser shows its colour, not an empty frame.
    assert share_of_colour(chooser, offered) > 0.4

    add_object(page, "cup", "Cup")
    expect(chooser).not_to_have_value(offered)
    add_object(page, "lamp", "Lamp")
    cup, lamp = (SceneObject.objects.get(study=bare_study, slug=s).colour for s in ("cup", "lamp"))
    assert cup == offered and lamp in OBJECT_COLOURS and lamp != cup
    for slug, colour in (("cup", cup), ("lamp", lamp)):
        assert share_of_colour(page.get_by_test_id(f"swatch-{slug}"), colour) > 0.4
    lamp_chooser = page.get_by_test_id("object-lamp").locator("input[type=color]")
    assert share_of_colour(lamp_chooser, lamp) > 0.4


def test_objects_are_added_in_place_with_a_slug_from_the_label_and_errors_in_the_form(
    page, login, bare_study
):
    page.set_default_timeout(30_000)
    login(ResearcherFactory().username)
    page.goto(f"/studies/{bare_study.slug}/objects/")
    page.get_by_test_id("editor-canvas").wait_for()
    loads = []
    page.on("framenavigated", lambda frame: loads.append(frame.url))

    page.get_by_test_id("new-label").fill("Red Cup")
    expect(page.get_by_test_id("new-slug")).to_have_value("red-cup")
    page.get_by_test_id("new-object").click()
    expect(page.get_by_test_id("object-red-cup")).to_be_visible()
    status = page.get_by_test_id("object-add-status")
    expect(status).to_have_text("Object red-cup added: select it and draw its hotspot.")
    expect(page.get_by_test_id("new-label")).to_have_value("")
    assert SceneObject.objects.get(study=bare_study).slug == "red-cup"

    # A slug typed in wins over the label's; a taken one is refused in the form, nothing added.
    page.get_by_test_id("new-label").fill("Lamp")
    page.get_by_test_id("new-slug").fill("red-cup")
    page.get_by_test_id("new-label").fill("Lamp shade")
    expect(page.get_by_test_id("new-slug")).to_have_value("red-cup")
    page.get_by_test_id("new-object").click()
    problems = page.get_by_test_id("object-add-problems")
    expect(problems).to_contain_text("slug: the study already has an object 'red-cup'")
    assert SceneObject.objects.filter(study=bare_study).count() == 1
    expect(page.get_by_test_id("new-label")).to_have_value("Lamp shade")
    assert page.get_by_test_id("object-list").locator("[data-object-row]").count() == 1
    assert serious_violations(page) == []

    page.get_by_test_id("new-slug").fill("lamp")
    page.get_by_test_id("new-object").click()
    expect(page.get_by_test_id("object-lamp")).to_be_visible()
    expect(problems).to_be_hidden()
    # The cup's row can now move down, and the new object's hotspot is drawn at once.
    expect(
        page.get_by_test_id("object-red-cup").get_by_role("button", name="Move Red Cup down")
    ).to_be_enabled()
    page.get_by_test_id("select-object-lamp").click()
    page.get_by_test_id("mode-rect").click()
    page.mouse.move(*at(page, 0.2, 0.2))
    page.mouse.down()
    page.mouse.move(*at(page, 0.4, 0.4), steps=4)
    page.mouse.up()
    wait_for_polygon(
        page, "lamp", lambda p: close(p, [[0.2, 0.2], [0.4, 0.2], [0.4, 0.4], [0.2, 0.4]])
    )
    assert loads == [], f"the page was loaded again: {loads}"


LAPTOP = {"width": 1366, "height": 768}
SIX = ("box", "cup", "lamp", "mug", "tray", "vase")


@pytest.fixture
def six_objects(transactional_db):
    study = StudyFactory(slug="six")
    SceneFactory(study=study)  # 400 x 300: at the column's width, taller than the window
    for order, slug in enumerate(SIX, start=1):
        SceneObjectFactory(study=study, slug=slug, label=slug.title(), order=order, polygon=[])
    return study


def in_view(page, test_id) -> bool:
    box = page.get_by_test_id(test_id).bounding_box()
    viewport = page.viewport_size
    return (
        box["y"] >= 0
        and box["x"] >= 0
        and box["y"] + box["height"] <= viewport["height"] + 0.5
        and box["x"] + box["width"] <= viewport["width"] + 0.5
    )


def test_at_1366_by_768_the_picture_fits_stays_in_view_and_a_lost_drag_is_said(
    page, login, six_objects
):
    page.set_default_timeout(30_000)
    page.set_viewport_size(LAPTOP)
    login(ResearcherFactory().username)
    page.goto(f"/studies/{six_objects.slug}/objects/")
    page.get_by_test_id("editor-canvas").wait_for()
    assert in_view(page, "editor-canvas"), "the picture's lower part is below the fold"

    # Selecting the sixth object scrolls the list, not the picture away.
    page.get_by_test_id("select-object-vase").click()
    assert in_view(page, "select-object-vase")
    assert in_view(page, "editor-canvas"), "the picture scrolled out of view"
    assert serious_violations(page) == []

    # A box drawn in the picture's lowest part is stored.
    page.get_by_test_id("mode-rect").click()
    page.mouse.move(*at(page, 0.6, 0.85))
    page.mouse.down()
    page.mouse.move(*at(page, 0.8, 0.92), steps=4)
    page.mouse.move(*at(page, 0.9, 0.98), steps=4)
    page.mouse.up()
    low = [[0.6, 0.85], [0.9, 0.85], [0.9, 0.98], [0.6, 0.98]]
    wait_for_polygon(page, "vase", lambda p: close(p, low))
    expect(page.get_by_test_id("save-status")).to_have_text("Saved Vase.")

    # Zoomed in, a box let go outside the part of the picture in view is said and not drawn.
    page.get_by_test_id("select-object-tray").click()
    page.get_by_test_id("zoom-in").click()
    page.get_by_test_id("zoom-in").click()
    scroll = page.locator("[data-editor-scroll]").bounding_box()
    page.get_by_test_id("mode-rect").click()
    page.mouse.move(scroll["x"] + scroll["width"] / 2, scroll["y"] + scroll["height"] / 2)
    page.mouse.down()
    page.mouse.move(
        scroll["x"] + scroll["width"] - 20, scroll["y"] + scroll["height"] - 20, steps=4
    )
    page.mouse.move(
        scroll["x"] + scroll["width"] + 40, scroll["y"] + scroll["height"] + 30, steps=4
    )
    page.mouse.up()
    status = page.get_by_test_id("save-status")
    expect(status).to_contain_text("let go outside the visible picture")
    expect(status).to_have_attribute("data-state", "failed")
    page.wait_for_timeout(300)
    assert polygon_of("tray") == []
    expect(page.get_by_test_id("hotspot-tray")).to_have_count(0)
