"""Labels of the memorise step sit next to their hotspots without covering one another."""

import pytest

from survey.presenters import LABEL_CHAR_WIDTH, LABEL_HEIGHT, object_drawings

pytestmark = pytest.mark.django_db


def test_demo_labels_do_not_overlap(demo_study):
    scene = demo_study.scene
    objects = list(demo_study.scene_objects.order_by("order"))
    boxes = []
    for obj in object_drawings(objects, width=scene.width, height=scene.height):
        x, y = float(obj.label_x), float(obj.label_y)
        half = len(obj.label) * LABEL_CHAR_WIDTH / 2
        boxes.append((x - half, y - LABEL_HEIGHT / 2, x + half, y + LABEL_HEIGHT / 2))
        assert x - half >= 0 and x + half <= scene.width
    for i, a in enumerate(boxes):
        for b in boxes[i + 1 :]:
            assert a[2] < b[0] or b[2] < a[0] or a[3] < b[1] or b[3] < a[1], (a, b)
