"""The scene as every page draws it: its objects' hotspots in the scene's own pixels."""

from collections.abc import Iterable
from dataclasses import dataclass

from studies.geometry import polygon_bbox
from studies.models import Scene, SceneObject


@dataclass(frozen=True)
class DrawnObject:
    """A scene object as `studies/_scene.html` draws it over a scene of `viewBox 0 0 width height`."""

    id: int
    slug: str
    label: str
    colour: str
    order: int
    # "x,y x,y …" in scene pixels; empty when the object has no hotspot to draw.
    points: str
    # The centre of the hotspot's box: where a small region's enlarged tap target sits.
    centre_x: str
    centre_y: str
    # Set by a page that shows labels or a choice.
    label_x: str = ""
    label_y: str = ""
    chosen: bool = False


def scene_drawing(*, scene: Scene, objects: Iterable[SceneObject]) -> list[DrawnObject]:
    """Return objects as the scene include draws them over scene, in their order."""
    return [drawn_object(obj, width=scene.width, height=scene.height) for obj in objects]


def drawn_object(obj: SceneObject, *, width: int, height: int) -> DrawnObject:
    """Return obj as the scene include draws it over a scene of width by height pixels."""
    polygon = obj.polygon
    points, centre_x, centre_y = "", "", ""
    if isinstance(polygon, list) and len(polygon) >= 3:
        points = " ".join(f"{x * width:.1f},{y * height:.1f}" for x, y in polygon)
        min_x, min_y, max_x, max_y = polygon_bbox(polygon)
        centre_x = f"{(min_x + max_x) / 2 * width:.1f}"
        centre_y = f"{(min_y + max_y) / 2 * height:.1f}"
    return DrawnObject(
        id=obj.pk,
        slug=obj.slug,
        label=obj.label,
        colour=obj.colour,
        order=obj.order,
        points=points,
        centre_x=centre_x,
        centre_y=centre_y,
    )
