"""The annotation page's own front end stays small: its JS and CSS under 60 KB uncompressed."""

from pathlib import Path

from django.conf import settings

BUDGET_BYTES = 60 * 1024


def test_the_annotation_pages_scripts_and_styles_fit_the_budget():
    folder = Path(settings.BASE_DIR) / "static" / "annotator"
    files = sorted([*folder.glob("*.js"), *folder.glob("*.css")])
    sizes = {path.name: path.stat().st_size for path in files}
    total = sum(sizes.values())
    assert total <= BUDGET_BYTES, (
        f"static/annotator holds {total} bytes of JS and CSS, over the {BUDGET_BYTES} byte budget: "
        + ", ".join(f"{name} {size}" for name, size in sorted(sizes.items(), key=lambda i: -i[1]))
    )
    assert "suggestions.js" in sizes
