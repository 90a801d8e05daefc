"""Every CSV file of the project is written through modeling.engine.cells, the one place, alike."""

import re
from pathlib import Path

import pytest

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


def _csv_downloads(study, run) -> list[str]:
    """Return the URL of every CSV download a researcher has of the study and one of its runs."""
    from django.urls import reverse

    from modeling.reports.downloads import CSV_TABLES
    from survey.exports import KINDS

    slug = study.slug
    urls = [
        reverse("annotator:export-annotations", args=[slug]),
        reverse("annotator:export-linguistic", args=[slug]),
        reverse("annotator:export-linguistic", args=[slug]) + "?source=gold",
        reverse("annotator:export-cues", args=[slug]),
        reverse("annotator:export-cues", args=[slug]) + "?source=gold",
        reverse("annotator:export-cue-intervals", args=[slug]),
        *(reverse("survey:export", args=[slug, kind]) for kind in KINDS),
        reverse("modeling:export_forms", args=[slug]),
        *(reverse("modeling:table", args=[slug, run.pk, name]) for name in CSV_TABLES),
    ]
    return urls


@pytest.mark.django_db
def test_every_csv_export_ends_its_lines_with_a_line_feed_only(seeded_demo, tmp_path):
    from django.contrib.auth.models import User
    from django.core.management import call_command
    from django.test import Client

    from modeling.models import ModelRun

    client = Client()
    client.force_login(User.objects.get(username="researcher"))
    run = ModelRun.objects.filter(study=seeded_demo, status=ModelRun.Status.FINISHED).first()
    files = {}
    for url in _csv_downloads(seeded_demo, run):
        response = client.get(url)
        assert response.status_code == 200, url
        files[url] = b"".join(response) if response.streaming else response.content
    quiet = open("/dev/null", "w")  # noqa: SIM115
    call_command(
        "export_annotations", seeded_demo.slug, str(tmp_path / "annotations"), stdout=quiet
    )
    call_command("export_engine_data", seeded_demo.slug, str(tmp_path / "engine"), stdout=quiet)
    call_command(
        "evaluate_study", seeded_demo.slug, "--bootstrap", "0", "--out", str(tmp_path / "run"),
        stdout=quiet,
    )  # fmt: skip
    for path in sorted(tmp_path.rglob("*.csv")):
        files[str(path.relative_to(tmp_path))] = path.read_bytes()
    # annotator 3 and cues 3, survey 4, forms.csv 1, run tables 9; export_annotations 4 (with
    # cues.csv and cue_intervals.csv), export_engine_data 3 (with forms.csv), evaluate_study 3.
    assert len(files) == 3 + 3 + 4 + 1 + 9 + 4 + 3 + 3, sorted(files)
    for name, data in files.items():
        assert data.endswith(b"\n"), name
        assert b"\r" not in data, f"{name} ends a line with CRLF"


@pytest.mark.django_db
def test_the_two_linguistic_tables_download_under_different_names(seeded_demo):
    from django.contrib.auth.models import User
    from django.test import Client

    client = Client()
    client.force_login(User.objects.get(username="researcher"))
    url = "/annotate/ofai-tube/export/linguistic.csv"
    names = [client.get(url + query)["Content-Disposition"] for query in ("", "?source=gold")]
    assert names == [
        'attachment; filename="ofai-tube-linguistic-mean.csv"',
        'attachment; filename="ofai-tube-linguistic-gold.csv"',
    ]
