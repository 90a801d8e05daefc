"""What the participant pages draw of a scene's objects: outline, tap target and label."""

from collections.abc import Collection, Sequence
from dataclasses import replace

from studies.models import SceneObject
from studies.presenters import DrawnObject, drawn_object

LABEL_CHAR_WIDTH = 8.5  # Scene pixels per character of a 15 px label, to keep labels apart.
LABEL_HEIGHT = 18

Box = tuple[float, float, float, float]


def label_positions(
    objects: Sequence[SceneObject], width: int, height: int
) -> list[tuple[float, float]]:
    """Return each label's centre: above its hotspot, else below it, else on it (scene pixels)."""
    placed: list[Box] = []
    positions = []

    def free(box: Box) -> bool:
        x0, y0, x1, y1 = box
        return all(x1 < a or x0 > c or y1 < b or y0 > d for a, b, c, d in placed)

    for obj in objects:
        xs = [x * width for x, _ in obj.polygon]
        ys = [y * height for _, y in obj.polygon]
        centre = (min(xs) + max(xs)) / 2
        half = len(obj.label) * LABEL_CHAR_WIDTH / 2
        candidates = [min(ys) - LABEL_HEIGHT / 2 - 4, max(ys) + LABEL_HEIGHT / 2 + 4]
        candidates.append((min(ys) + max(ys)) / 2)
        for y in candidates:
            box = (centre - half, y - LABEL_HEIGHT / 2, centre + half, y + LABEL_HEIGHT / 2)
            if free(box) and LABEL_HEIGHT / 2 <= y <= height - LABEL_HEIGHT / 2:
                break
        placed.append(box)
        positions.append((min(max(centre, half), width - half), y))
    return positions


def object_drawings(
    objects: Sequence[SceneObject], *, width: int, height: int, chosen: Collection[str] = ()
) -> list[DrawnObject]:
    """Return the drawings of a scene's objects in their order; chosen holds the selected slugs."""
    return [
        replace(
            drawn_object(obj, width=width, height=height),
            label_x=f"{label_x:.1f}",
            label_y=f"{label_y:.1f}",
            chosen=obj.slug in chosen,
        )
        for obj, (label_x, label_y) in zip(
            objects, label_positions(objects, width, height), strict=True
        )
    ]
