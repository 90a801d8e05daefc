"""The builder's, the annotation page's and the media pages' own front ends stay small: JS + CSS under 60 KB each."""

from pathlib import Path

import pytest
from django.conf import settings

BUDGET_BYTES = 60 * 1024


@pytest.mark.parametrize(
    ("folder", "main_module"),
    [("studies", "hotspot-editor.js"), ("annotator", "annotate.js"), ("media", "bulk-upload.js")],
)
def test_the_scripts_and_styles_fit_the_budget(folder, main_module):
    files = sorted(
        [
            *(Path(settings.BASE_DIR) / "static" / folder).glob("*.js"),
            *(Path(settings.BASE_DIR) / "static" / folder).glob("*.css"),
        ]
    )
    sizes = {path.name: path.stat().st_size for path in files}
    total = sum(sizes.values())
    assert total <= BUDGET_BYTES, (
        f"static/{folder} holds {total} bytes of JS and CSS, over the {BUDGET_BYTES} byte budget: "
        + ", ".join(f"{name} {size}" for name, size in sorted(sizes.items(), key=lambda i: -i[1]))
    )
    assert main_module in sizes
