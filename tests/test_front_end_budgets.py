"""The builder's, the annotation page's (and its cue lane's) and the media pages' own front ends
stay small: JS + CSS under 60 KB each."""

import re
from pathlib import Path

import pytest
from django.conf import settings

BUDGET_BYTES = 60 * 1024
IMPORT = re.compile(r"""^\s*import\b[^"']*["'](\.{1,2}/[^"']+)["']""", re.M)


def loaded_modules(main: Path) -> set[Path]:
    """Return main and every module it imports, directly or through another, as the page loads them."""
    seen: set[Path] = set()
    waiting = [main.resolve()]
    while waiting:
        module = waiting.pop()
        if module in seen:
            continue
        seen.add(module)
        for target in IMPORT.findall(module.read_text(encoding="utf-8")):
            waiting.append((module.parent / target).resolve())
    return seen


@pytest.mark.parametrize(
    ("folder", "main_module"),
    [
        ("studies", "hotspot-editor.js"),
        ("annotator", "annotate.js"),
        ("cues", "cue-page.js"),
        ("media", "bulk-upload.js"),
    ],
)
def test_the_scripts_and_styles_fit_the_budget(folder, main_module):
    # The folder's own scripts and styles, and whatever else the main module imports (the
    # common modules that talk to the server, a module of another folder).
    own = Path(settings.BASE_DIR) / "static" / folder
    files = {*own.glob("*.js"), *own.glob("*.css")} | loaded_modules(own / main_module)
    sizes = {path.name: path.stat().st_size for path in sorted(files)}
    total = sum(sizes.values())
    assert total <= BUDGET_BYTES, (
        f"static/{folder} holds {total} bytes of JS and CSS, over the {BUDGET_BYTES} byte budget: "
        + ", ".join(f"{name} {size}" for name, size in sorted(sizes.items(), key=lambda i: -i[1]))
    )
    assert main_module in sizes


def test_the_budget_counts_what_a_module_imports_from_elsewhere():
    main = Path(settings.BASE_DIR) / "static" / "annotator" / "annotate.js"
    names = {path.relative_to(main.parents[1]).as_posix() for path in loaded_modules(main)}
    assert {"annotator/annotate.js", "annotator/sync.js", "common/http.js"} <= names
