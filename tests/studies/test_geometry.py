"""Hotspot geometry: area, box, overlap, the too-small and outside-the-image rules."""

import pytest

from studies.geometry import (
    hotspot_warnings,
    point_in_polygon,
    polygon_area,
    polygon_bbox,
    polygon_outside,
    polygons_overlap,
    segments_cross,
    tap_size_px,
)

SQUARE = [[0.1, 0.1], [0.3, 0.1], [0.3, 0.3], [0.1, 0.3]]


def shifted(polygon, dx, dy=0.0):
    return [[x + dx, y + dy] for x, y in polygon]


def test_area_and_box_of_a_square_either_orientation():
    assert polygon_area(SQUARE) == pytest.approx(0.04)
    assert polygon_area(list(reversed(SQUARE))) == pytest.approx(0.04)
    assert polygon_bbox(SQUARE) == (0.1, 0.1, 0.3, 0.3)


def test_area_of_a_triangle():
    assert polygon_area([[0, 0], [1, 0], [0, 1]]) == pytest.approx(0.5)


@pytest.mark.parametrize(
    ("polygon", "outside"),
    [
        (SQUARE, False),
        ([[0, 0], [1, 0], [1, 1]], False),
        ([[0, 0], [1.01, 0], [1, 1]], True),
        ([[-0.001, 0], [1, 0], [1, 1]], True),
        ([[0, 0], [True, 0], [1, 1]], True),
        ([[0, 0], [0.5], [1, 1]], True),
        ("not a list", True),
    ],
)
def test_polygon_outside(polygon, outside):
    assert polygon_outside(polygon) is outside


def test_segments_cross_only_inside_both():
    assert segments_cross([0, 0], [1, 1], [0, 1], [1, 0])
    assert not segments_cross([0, 0], [1, 0], [0, 1], [1, 1])  # parallel
    assert not segments_cross([0, 0], [1, 0], [1, 0], [1, 1])  # they touch at an end
    assert not segments_cross([0, 0], [0.4, 0.4], [0, 1], [1, 0])  # would meet further on


def test_point_in_polygon():
    assert point_in_polygon([0.2, 0.2], SQUARE)
    assert not point_in_polygon([0.5, 0.2], SQUARE)
    concave = [[0, 0], [1, 0], [1, 1], [0.5, 0.2], [0, 1]]
    assert not point_in_polygon([0.5, 0.5], concave)
    assert point_in_polygon([0.2, 0.3], concave)


def test_overlap_by_crossing_edges():
    assert polygons_overlap(SQUARE, shifted(SQUARE, 0.1, 0.1))


def test_overlap_when_one_holds_the_other():
    inner = [[0.15, 0.15], [0.2, 0.15], [0.2, 0.2]]
    assert polygons_overlap(SQUARE, inner)
    assert polygons_overlap(inner, SQUARE)


def test_equal_polygons_overlap():
    assert polygons_overlap(SQUARE, [list(point) for point in SQUARE])


def test_apart_or_sharing_an_edge_is_no_overlap():
    assert not polygons_overlap(SQUARE, shifted(SQUARE, 0.5))
    assert not polygons_overlap(SQUARE, shifted(SQUARE, 0.2))  # shares the edge x = 0.3


def test_boxes_meet_but_shapes_do_not():
    lower_left = [[0.0, 0.0], [0.4, 0.0], [0.0, 0.4]]
    upper_right = [[0.4, 0.4], [0.1, 0.4], [0.4, 0.1]]
    assert not polygons_overlap(lower_left, upper_right)


def test_tap_size_on_a_phone():
    # A 800 x 600 scene shown 390 px wide is 292.5 px high: 0.2 of it is 78 x 58.5 px.
    assert tap_size_px(SQUARE, width=800, height=600) == pytest.approx((78, 58.5))


def test_warnings_for_a_small_hotspot_name_its_size():
    tiny = [[0.5, 0.5], [0.54, 0.5], [0.54, 0.54], [0.5, 0.54]]  # 15.6 x 11.7 px
    warnings = hotspot_warnings(objects=[("cup", tiny)], width=800, height=600)
    assert warnings == [
        "cup is 16 x 12 px on a 390 px wide phone, smaller than 24 x 24 px: participants may "
        "miss it when they tap; draw it larger if the picture allows."
    ]


def test_warning_when_only_one_side_is_too_small():
    thin = [[0.1, 0.5], [0.9, 0.5], [0.9, 0.52], [0.1, 0.52]]
    assert len(hotspot_warnings(objects=[("rail", thin)], width=800, height=600)) == 1


def test_warnings_for_each_overlapping_pair():
    objects = [("a", SQUARE), ("b", shifted(SQUARE, 0.1)), ("c", shifted(SQUARE, 0.6))]
    assert hotspot_warnings(objects=objects, width=400, height=400) == [
        "a and b overlap: a click in the shared area selects only the one drawn on top."
    ]


def test_no_warnings_for_large_separate_hotspots_and_invalid_ones_are_skipped():
    objects = [("a", SQUARE), ("b", shifted(SQUARE, 0.5)), ("bad", [[0, 0], [2, 2], [0, 1]])]
    assert hotspot_warnings(objects=objects, width=400, height=400) == []
    assert hotspot_warnings(objects=[("a", SQUARE)], width=0, height=0) == []
