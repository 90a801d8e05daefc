"""The documentation a citation or a link points at exists: docs/ files, their sections, the CLI."""

import os
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SKIPPED = {".git", ".venv", "media", "staticfiles", "node_modules", ".pytest_cache", ".ruff_cache"}
SUFFIXES = {".py", ".html", ".js", ".md", ".toml", ".txt", ".cfg", ".ini", ".sh"}
# Spelled in two parts so that this file does not cite it either.
MISSING_NOTES = "DESIGN" + ".md"
DOCS_PATH = re.compile(r"(?<![\w/.])docs/[\w./-]+?\.md(?:#[\w-]+)?")
MARKDOWN_LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
HEADING = re.compile(r"^#{1,6}\s+(.+?)\s*$", re.MULTILINE)


def _text_files() -> list[Path]:
    """Return the project's text files: code, templates, scripts and documentation."""
    files = []
    for folder, subfolders, names in os.walk(ROOT):
        subfolders[:] = sorted(d for d in subfolders if d not in SKIPPED)
        for name in sorted(names):
            path = Path(folder, name)
            if path.suffix in SUFFIXES or name in {"Makefile", "run"}:
                files.append(path)
    return files


def _anchors(markdown: Path) -> set[str]:
    """Return the anchors GitHub gives the headings of a Markdown file."""
    text = markdown.read_text(encoding="utf-8")
    return {
        re.sub(r"[^\w\- ]", "", heading.lower()).replace(" ", "-")
        for heading in HEADING.findall(text)
    }


def _broken(target: Path, anchor: str, where: str) -> list[str]:
    if not target.exists():
        return [f"{where}: {target.relative_to(ROOT)} does not exist"]
    if anchor and target.suffix == ".md" and anchor not in _anchors(target):
        return [f"{where}: {target.relative_to(ROOT)} has no section #{anchor}"]
    return []


def test_no_file_cites_the_design_notes_that_are_not_in_the_repository():
    citing = [
        f"{path.relative_to(ROOT)}:{number}"
        for path in _text_files()
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if MISSING_NOTES in line
    ]
    assert not citing, "cite docs/design.md instead:\n" + "\n".join(citing)


def test_every_docs_path_cited_exists_with_its_section():
    broken = []
    for path in _text_files():
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for cited in DOCS_PATH.findall(line):
                name, _, anchor = cited.partition("#")
                broken += _broken(ROOT / name, anchor, f"{path.relative_to(ROOT)}:{number}")
    assert not broken, "\n".join(broken)


def test_every_relative_link_of_the_markdown_files_leads_somewhere():
    broken = []
    for path in _text_files():
        if path.suffix != ".md":
            continue
        text = path.read_text(encoding="utf-8")
        for number, line in enumerate(text.splitlines(), 1):
            for link in MARKDOWN_LINK.findall(line):
                if re.match(r"[a-z]+:", link):  # http:, https:, mailto:
                    continue
                name, _, anchor = link.partition("#")
                target = path if not name else (path.parent / name).resolve()
                broken += _broken(target, anchor, f"{path.relative_to(ROOT)}:{number}")
    assert not broken, "\n".join(broken)


def test_the_engine_command_line_points_at_the_design_document():
    from modeling.engine.cli import _parser

    help_text = _parser().format_help()
    assert "docs/design.md" in help_text
    assert MISSING_NOTES not in help_text
    assert (ROOT / "docs" / "design.md").exists()
