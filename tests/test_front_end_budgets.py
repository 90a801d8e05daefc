"""The study builder's own front end stays small: its JS and CSS under 60 KB uncompressed."""

from pathlib import Path

from django.conf import settings

BUDGET_BYTES = 60 * 1024


def test_the_builders_scripts_and_styles_fit_the_budget():
    folder = Path(settings.BASE_DIR) / "static" / "studies"
    files = sorted([*folder.glob("*.js"), *folder.glob("*.css")])
    sizes = {path.name: path.stat().st_size for path in files}
    total = sum(sizes.values())
    assert total <= BUDGET_BYTES, (
        f"static/studies holds {total} bytes of JS and CSS, over the {BUDGET_BYTES} byte budget: "
        + ", ".join(f"{name} {size}" for name, size in sorted(sizes.items(), key=lambda i: -i[1]))
    )
    assert "hotspot-editor.js" in sizes
