"""The one scene drawing: hotspots in the scene's own pixels, and the include's modes."""

from types import SimpleNamespace

from django.template.loader import render_to_string

from studies.models import Scene, SceneObject
from studies.presenters import scene_drawing

SCENE = Scene(width=200, height=100)
BOX = SceneObject(
    pk=7, slug="box", label="Box", colour="#ff0000", order=1,
    polygon=[[0.1, 0.2], [0.3, 0.2], [0.3, 0.6]],
)  # fmt: skip
CUP = SceneObject(pk=8, slug="cup", label="Cup", colour="#00ff00", order=2, polygon=[])


def drawn_scene(**context) -> str:
    scene = SimpleNamespace(width=200, height=100, image=SimpleNamespace(url="/media/scene.svg"))
    objects = scene_drawing(scene=SCENE, objects=[BOX, CUP])
    return render_to_string("studies/_scene.html", {"scene": scene, "objects": objects, **context})


def test_points_are_scene_pixels_and_the_centre_is_the_box_centre():
    box, _ = scene_drawing(scene=SCENE, objects=[BOX, CUP])
    assert (box.id, box.slug, box.label, box.colour, box.order) == (7, "box", "Box", "#ff0000", 1)
    assert box.points == "20.0,20.0 60.0,20.0 60.0,60.0"
    assert (box.centre_x, box.centre_y) == ("40.0", "40.0")
    assert not box.chosen and box.label_x == box.label_y == ""


def test_an_object_without_a_hotspot_has_nothing_to_draw():
    _, cup = scene_drawing(scene=SCENE, objects=[BOX, CUP])
    assert (cup.points, cup.centre_x, cup.centre_y) == ("", "", "")


def test_outline_draws_each_hotspot_with_its_title_over_the_scene_pixels():
    html = drawn_scene(mode="outline")
    assert '<div class="scene" data-scene>' in html
    assert 'viewBox="0 0 200 100"' in html
    assert html.count("<polygon") == 1
    assert 'data-object="7" points="20.0,20.0 60.0,20.0 60.0,60.0"' in html
    assert "<title>Box</title>" in html
    assert "scene-label" not in html


def test_numbered_outline_names_each_hotspot_at_its_centre():
    html = drawn_scene(mode="outline", numbered=True, scene_class="hotspot-preview")
    assert '<div class="hotspot-preview" data-scene>' in html
    assert 'x="40.0" y="40.0"' in html
    assert ">1. Box</text>" in html
    assert "Cup" not in html


def test_editor_mode_draws_the_canvas_the_editor_script_redraws():
    html = drawn_scene(mode="editor")
    assert '<div class="editor-frame" data-zoom-frame>' in html
    assert 'alt=""' in html
    assert 'data-testid="editor-canvas" tabindex="0" role="application"' in html
    assert 'viewBox="0 0 200 100"' in html
    # data-index is the object's place among all objects, as the script's state counts them.
    assert 'data-testid="hotspot-box" data-index="0"' in html
    assert "hotspot-cup" not in html
