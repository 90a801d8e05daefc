"""The scene's objects as the participant pages draw them: outlines, tap targets and labels."""

from studies.models import SceneObject
from survey.presenters import LABEL_CHAR_WIDTH, LABEL_HEIGHT, label_positions, object_drawings


def _object(slug: str, polygon: list[list[float]], label: str = "") -> SceneObject:
    return SceneObject(slug=slug, label=label or slug, colour="#ff0000", polygon=polygon)


def _square(x0: float, y0: float, x1: float, y1: float) -> list[list[float]]:
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def test_a_label_sits_above_its_hotspot_when_there_is_room():
    # A 1000 x 500 scene; the hotspot spans x 200..400 and y 200..300 in pixels.
    (position,) = label_positions([_object("cup", _square(0.2, 0.4, 0.4, 0.6))], 1000, 500)
    assert position == (300.0, 200 - LABEL_HEIGHT / 2 - 4)


def test_a_label_that_would_cover_an_earlier_one_goes_below_its_hotspot():
    first = _object("cup", _square(0.2, 0.4, 0.4, 0.6))
    second = _object("mug", _square(0.21, 0.4, 0.39, 0.5))
    above, below = label_positions([first, second], 1000, 500)
    assert above == (300.0, 200 - LABEL_HEIGHT / 2 - 4)
    assert below == (300.0, 250 + LABEL_HEIGHT / 2 + 4)


def test_a_label_without_room_above_or_below_sits_on_its_hotspot():
    (position,) = label_positions([_object("wall", _square(0.2, 0.0, 0.4, 1.0))], 1000, 500)
    assert position == (300.0, 250.0)


def test_a_label_at_the_edge_stays_inside_the_scene():
    label = "a long label"
    (position,) = label_positions([_object("cup", _square(0.0, 0.4, 0.02, 0.6), label)], 1000, 500)
    assert position[0] == len(label) * LABEL_CHAR_WIDTH / 2


def test_a_drawing_holds_the_outline_the_tap_target_and_the_label_in_pixels():
    cup = _object("cup", _square(0.2, 0.4, 0.4, 0.6), "Cup")
    mug = _object("mug", _square(0.6, 0.4, 0.8, 0.6), "Mug")
    first, second = object_drawings([cup, mug], width=1000, height=500, chosen=["mug"])
    assert first.points == "200.0,200.0 400.0,200.0 400.0,300.0 200.0,300.0"
    assert (first.centre_x, first.centre_y) == ("300.0", "250.0")
    assert (first.label_x, first.label_y) == ("300.0", f"{200 - LABEL_HEIGHT / 2 - 4:.1f}")
    assert (first.slug, first.label, first.colour) == ("cup", "Cup", "#ff0000")
    assert (first.chosen, second.chosen) == (False, True)
