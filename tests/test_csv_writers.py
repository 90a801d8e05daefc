"""Every CSV file of the project is written through modeling.engine.cells, the one place."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WRITERS = re.compile(r"csv\.writer\(|csv\.DictWriter\(|\.to_csv\(")
ONE_PLACE = ROOT / "modeling" / "engine" / "cells.py"


def test_no_csv_writer_bypasses_the_formula_rule():
    found = []
    for folder in ("config", "studies", "annotator", "survey", "modeling", "scripts", "benchmarks"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            if path == ONE_PLACE:
                continue
            for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
                if WRITERS.search(line):
                    found.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not found, "write CSV with cells.write_rows or cells.frame_csv:\n" + "\n".join(found)
