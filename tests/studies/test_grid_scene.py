"""The generated grid scene: one box per object, inside the picture, none overlapping."""

from studies.grid_scene import (
    SCENE_HEIGHT,
    SCENE_WIDTH,
    grid_hotspots,
    grid_scene_create,
    grid_scene_svg,
)
from studies.models import SceneObject
from tests.factories import StudyFactory


def test_every_object_gets_its_own_box_inside_the_picture():
    for n in (1, 2, 7, 12):
        boxes = grid_hotspots(n)
        assert len(boxes) == n
        corners = [(box[0], box[2]) for box in boxes]
        assert all(0 <= x0 < x1 <= 1 and 0 <= y0 < y1 <= 1 for (x0, y0), (x1, y1) in corners)
        for k, ((ax0, ay0), (ax1, ay1)) in enumerate(corners):
            for (bx0, by0), (bx1, by1) in corners[k + 1 :]:
                assert ax1 <= bx0 or bx1 <= ax0 or ay1 <= by0 or by1 <= ay0


def test_the_scene_and_its_objects_are_created_in_order_and_labelled_by_slug(db):
    study = StudyFactory(slug="grid")
    grid_scene_create(study=study, slugs=["box", "lamp"])
    assert (study.scene.width, study.scene.height) == (SCENE_WIDTH, SCENE_HEIGHT)
    assert ">lamp</text>" in study.scene.image.read().decode()
    objects = SceneObject.objects.filter(study=study).order_by("order")
    assert [(o.slug, o.label, o.order) for o in objects] == [
        ("box", "box", 1),
        ("lamp", "lamp", 2),
    ]
    assert [o.polygon for o in objects] == grid_hotspots(2)


def test_labels_are_escaped_in_the_picture():
    assert b">a &amp; b</text>" in grid_scene_svg(["a & b"], ["#000000"])
