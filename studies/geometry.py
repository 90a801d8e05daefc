"""Plane geometry of hotspot polygons in normalised 0..1 coordinates: size, overlap, bounds."""

from collections.abc import Sequence
from itertools import combinations

Point = Sequence[float]
Polygon = Sequence[Point]

# A participant on a phone sees the scene this many CSS px wide (an iPhone 12-15 in portrait).
PHONE_WIDTH_PX = 390
# The smallest target a finger hits reliably (WCAG 2.2, 2.5.8 "Target Size (Minimum)").
MIN_TAP_PX = 24


def polygon_area(polygon: Polygon) -> float:
    """Return the area of polygon (shoelace formula, orientation ignored)."""
    total = 0.0
    for (x1, y1), (x2, y2) in _edges(polygon):
        total += x1 * y2 - x2 * y1
    return abs(total) / 2


def polygon_bbox(polygon: Polygon) -> tuple[float, float, float, float]:
    """Return (min_x, min_y, max_x, max_y) of polygon."""
    xs = [point[0] for point in polygon]
    ys = [point[1] for point in polygon]
    return min(xs), min(ys), max(xs), max(ys)


def polygon_outside(polygon: object) -> bool:
    """Return whether any point of polygon lies outside the image (or is not a number pair)."""
    if not isinstance(polygon, list | tuple):
        return True
    for point in polygon:
        if not isinstance(point, list | tuple) or len(point) != 2:
            return True
        for value in point:
            if isinstance(value, bool) or not isinstance(value, int | float):
                return True
            if not 0.0 <= value <= 1.0:
                return True
    return False


def point_in_polygon(point: Point, polygon: Polygon) -> bool:
    """Return whether point lies strictly inside polygon (even-odd ray casting)."""
    x, y = point
    inside = False
    for (x1, y1), (x2, y2) in _edges(polygon):
        if (y1 > y) != (y2 > y):
            crossing = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
            if x < crossing:
                inside = not inside
    return inside


def segments_cross(a: Point, b: Point, c: Point, d: Point) -> bool:
    """Return whether segments ab and cd cross at a point inside both (touching is not)."""
    d1, d2 = _turn(c, d, a), _turn(c, d, b)
    d3, d4 = _turn(a, b, c), _turn(a, b, d)
    return d1 * d2 < 0 and d3 * d4 < 0


def _boxes_apart(a_box: tuple[float, ...], b_box: tuple[float, ...]) -> bool:
    return (
        a_box[2] <= b_box[0] or b_box[2] <= a_box[0] or a_box[3] <= b_box[1] or b_box[3] <= a_box[1]
    )


def polygons_overlap(first: Polygon, second: Polygon) -> bool:
    """Return whether the insides of two polygons share some area (a shared edge is not)."""
    if _boxes_apart(polygon_bbox(first), polygon_bbox(second)):
        return False
    for a, b in _edges(first):
        for c, d in _edges(second):
            if segments_cross(a, b, c, d):
                return True
    # No edges cross: one lies inside the other, or they are apart. A vertex, or for equal
    # shapes (all vertices on the other's border) an inner point, tells which.
    for inner, outer in ((first, second), (second, first)):
        probes = [*inner, _inner_point(inner)]
        if any(probe is not None and point_in_polygon(probe, outer) for probe in probes):
            return True
    return False


def tap_size_px(polygon: Polygon, *, width: int, height: int) -> tuple[float, float]:
    """Return the bounding box of polygon in CSS px when the scene is shown PHONE_WIDTH_PX wide."""
    min_x, min_y, max_x, max_y = polygon_bbox(polygon)
    scale_y = PHONE_WIDTH_PX * height / width
    return (max_x - min_x) * PHONE_WIDTH_PX, (max_y - min_y) * scale_y


def hotspot_warnings(
    *, objects: list[tuple[str, list[list[float]]]], width: int, height: int
) -> list[str]:
    """Return one message per hotspot too small to tap on a phone and per overlapping pair.

    objects are (name, polygon) pairs; polygons that are not valid point lists are skipped
    (validation reports them), so are scenes without a size.
    """
    usable = [(name, polygon) for name, polygon in objects if _usable(polygon)]
    if width <= 0 or height <= 0:
        return []
    warnings = []
    for name, polygon in usable:
        across, down = tap_size_px(polygon, width=width, height=height)
        if across < MIN_TAP_PX or down < MIN_TAP_PX:
            warnings.append(
                f"{name} is {across:.0f} x {down:.0f} px on a {PHONE_WIDTH_PX} px wide phone, "
                f"smaller than {MIN_TAP_PX} x {MIN_TAP_PX} px: participants may miss it when "
                "they tap; draw it larger if the picture allows."
            )
    # Each save answers these warnings: boxes are computed once, and most pairs stop there.
    boxes = [polygon_bbox(polygon) for _, polygon in usable]
    for (i, (first_name, first)), (j, (second_name, second)) in combinations(enumerate(usable), 2):
        if not _boxes_apart(boxes[i], boxes[j]) and polygons_overlap(first, second):
            warnings.append(
                f"{first_name} and {second_name} overlap: a click in the shared area "
                "selects only the one drawn on top."
            )
    return warnings


def _usable(polygon: object) -> bool:
    return isinstance(polygon, list | tuple) and len(polygon) >= 3 and not polygon_outside(polygon)


def _edges(polygon: Polygon):
    count = len(polygon)
    for index in range(count):
        yield polygon[index], polygon[(index + 1) % count]


def _turn(a: Point, b: Point, c: Point) -> float:
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _inner_point(polygon: Polygon) -> tuple[float, float] | None:
    """Return a point strictly inside polygon, or None for a degenerate one."""
    # The midpoint of the widest horizontal chord through the middle of the box is inside.
    _, min_y, _, max_y = polygon_bbox(polygon)
    y = (min_y + max_y) / 2
    crossings = []
    for (x1, y1), (x2, y2) in _edges(polygon):
        if (y1 > y) != (y2 > y):
            crossings.append(x1 + (y - y1) * (x2 - x1) / (y2 - y1))
    crossings.sort()
    chords = [(crossings[i], crossings[i + 1]) for i in range(0, len(crossings) - 1, 2)]
    if not chords:
        return None
    left, right = max(chords, key=lambda chord: chord[1] - chord[0])
    if right - left <= 0:
        return None
    return (left + right) / 2, y
