"""The generated scene of a study without a picture: one labelled, coloured box per object."""

import math

from django.core.files.base import ContentFile
from django.db import transaction
from django.utils.html import escape

from studies.models import Scene, SceneObject, Study
from studies.palette import OBJECT_COLOURS

SCENE_WIDTH, SCENE_HEIGHT = 960, 640


def _grid(n: int) -> tuple[int, int]:
    """Return (columns, rows) of the smallest near-square grid holding n cells."""
    columns = max(1, math.ceil(math.sqrt(n * SCENE_WIDTH / SCENE_HEIGHT)))
    columns = min(columns, n) if n else 1
    return columns, max(1, math.ceil(n / columns))


def grid_hotspots(n: int) -> list[list[list[float]]]:
    """Return n rectangular hotspot polygons, one per grid cell, in normalised coordinates."""
    columns, rows = _grid(n)
    inset = 0.08
    polygons = []
    for k in range(n):
        col, row = k % columns, k // columns
        x0, x1 = (col + inset) / columns, (col + 1 - inset) / columns
        y0, y1 = (row + inset) / rows, (row + 1 - inset) / rows
        polygons.append(
            [[round(x, 4), round(y, 4)] for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
        )
    return polygons


def grid_scene_svg(labels: list[str], colours: list[str]) -> bytes:
    """Return an SVG scene with one labelled, coloured box per object on a neutral grid."""
    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{SCENE_WIDTH}" height="{SCENE_HEIGHT}" '
        f'viewBox="0 0 {SCENE_WIDTH} {SCENE_HEIGHT}" font-family="sans-serif">',
        f'<rect width="{SCENE_WIDTH}" height="{SCENE_HEIGHT}" fill="#f4f5f7"/>',
    ]
    for polygon, label, colour in zip(grid_hotspots(len(labels)), labels, colours, strict=True):
        (x0, y0), (x1, _), (_, y1), _ = polygon
        x, y = x0 * SCENE_WIDTH, y0 * SCENE_HEIGHT
        w, h = (x1 - x0) * SCENE_WIDTH, (y1 - y0) * SCENE_HEIGHT
        size = max(12, min(28, h / 5))
        parts.append(
            f'<rect x="{x:.1f}" y="{y:.1f}" width="{w:.1f}" height="{h:.1f}" rx="10" '
            f'fill="#ffffff" stroke="{colour}" stroke-width="6"/>'
            f'<text x="{x + w / 2:.1f}" y="{y + h / 2:.1f}" text-anchor="middle" '
            f'dominant-baseline="middle" font-size="{size:.0f}" fill="#222">{escape(label)}</text>'
        )
    parts.append("</svg>")
    return "\n".join(parts).encode()


@transaction.atomic
def grid_scene_create(*, study: Study, slugs: list[str]) -> None:
    """Give study the generated grid scene and one object per slug, labelled by it, in order."""
    colours = [OBJECT_COLOURS[k % len(OBJECT_COLOURS)] for k in range(len(slugs))]
    Scene.objects.create(
        study=study,
        image=ContentFile(grid_scene_svg(slugs, colours), name="scene.svg"),
        width=SCENE_WIDTH,
        height=SCENE_HEIGHT,
    )
    SceneObject.objects.bulk_create(
        SceneObject(study=study, slug=slug, label=slug, colour=colour, order=k, polygon=polygon)
        for k, (slug, colour, polygon) in enumerate(
            zip(slugs, colours, grid_hotspots(len(slugs)), strict=True), start=1
        )
    )
