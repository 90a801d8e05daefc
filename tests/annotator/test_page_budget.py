"""The annotation page's own front end stays small: its JS and CSS under 60 KB uncompressed."""

import re
from pathlib import Path

from django.conf import settings

BUDGET_BYTES = 60 * 1024
STATIC = Path(settings.BASE_DIR) / "static"


def page_files() -> set[Path]:
    """Return the annotator's CSS and every module annotate.js imports, followed transitively."""
    folder = STATIC / "annotator"
    found = {folder / "annotator.css"}
    todo = [folder / "annotate.js"]
    while todo:
        path = todo.pop()
        if path in found:
            continue
        found.add(path)
        for name in re.findall(r'from\s+"\./([\w.-]+\.js)"', path.read_text()):
            todo.append(folder / name)
    return found


def test_the_annotation_pages_scripts_and_styles_fit_the_budget():
    sizes = {path.name: path.stat().st_size for path in page_files()}
    total = sum(sizes.values())
    assert total <= BUDGET_BYTES, (
        f"The annotation page loads {total} bytes of its own JS and CSS, over the {BUDGET_BYTES} "
        "byte budget: "
        + ", ".join(f"{name} {size}" for name, size in sorted(sizes.items(), key=lambda i: -i[1]))
    )
    assert {"annotate.js", "mention-list.js", "annotator.css"} <= set(sizes)
