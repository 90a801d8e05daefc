"""Formula injection: engine data exports round-trip hostile ids; report tables neutralise them."""

import csv
import io
import json

import pytest
from django.core.management import call_command
from django.urls import reverse

from modeling.engine.io import read_linguistic, read_responses, write_engine_csvs
from modeling.reports.downloads import CSV_TABLES, csv_table
from survey.models import Participant

pytestmark = pytest.mark.django_db

IDS = ["=x", "-3", "+1", "@me", "'=q", "''-r", "'plain", '=HYPERLINK("http://x")']
STARTS = ("=", "+", "-", "@", "\t", "\r")


def _cells(text: str):
    for row in csv.reader(io.StringIO(text, newline="")):
        yield from row


def _assert_safe(text: str, where: str):
    for cell in _cells(text):
        if cell.startswith("-"):
            float(cell)  # only numbers may begin with a minus sign
        else:
            assert not cell.startswith(STARTS), (where, cell)


@pytest.fixture
def hostile_csvs(engine_csvs, tmp_path):
    """The simulated data set with participant ids that a spreadsheet would run."""
    linguistic, responses = read_linguistic(engine_csvs[0]), read_responses(engine_csvs[1])
    responses = responses.reset_index(drop=True)
    responses.loc[: len(IDS) - 1, "participant"] = IDS
    return write_engine_csvs(linguistic, responses, tmp_path / "hostile")


def test_engine_data_round_trips_hostile_participant_ids(hostile_csvs, tmp_path):
    def participants(slug):
        return sorted(
            Participant.objects.filter(study__slug=slug).values_list("worker_id", flat=True)
        )

    written = [r["participant"] for r in csv.DictReader(hostile_csvs[1].open(newline=""))]
    assert written[: len(IDS)] == [
        "'=x", "'-3", "'+1", "'@me", "''=q", "'''-r", "'plain", "'=HYPERLINK(\"http://x\")",
    ]  # fmt: skip
    out = io.StringIO()
    call_command(
        "import_engine_data", "first", "--linguistic", str(hostile_csvs[0]),
        "--responses", str(hostile_csvs[1]), "--create", stdout=out,
    )  # fmt: skip
    assert set(IDS) <= set(participants("first"))
    call_command("export_engine_data", "first", str(tmp_path / "export"), stdout=out)
    exported = (tmp_path / "export" / "responses.csv").read_text(encoding="utf-8")
    _assert_safe(exported, "responses.csv")
    _assert_safe((tmp_path / "export" / "linguistic.csv").read_text(), "linguistic.csv")
    assert set(written) == {r["participant"] for r in csv.DictReader(io.StringIO(exported))}
    call_command(
        "import_engine_data", "again", "--linguistic", str(tmp_path / "export" / "linguistic.csv"),
        "--responses", str(tmp_path / "export" / "responses.csv"), "--create", stdout=out,
    )  # fmt: skip
    assert participants("again") == participants("first")


def _hostile_run(run):
    """Give the run's predictions monologue and object ids that a spreadsheet would run."""
    evaluation = run.evaluation.to_dict()
    for prediction in evaluation["predictions"]:
        prediction["monologue"] = "=" + prediction["monologue"]
        prediction["object"] = "@" + prediction["object"]
    run.evaluation_json = json.dumps(evaluation)
    run.save(update_fields=["evaluation_json"])
    return run


def test_every_report_table_is_neutralised(finished_run, client, researcher):
    run = _hostile_run(finished_run)
    client.force_login(researcher)
    for name in CSV_TABLES:
        response = client.get(reverse("modeling:table", args=[run.study.slug, run.pk, name]))
        assert response.status_code == 200, name
        text = response.content.decode()
        assert text == csv_table(run.evaluation, name)
        _assert_safe(text, name)
    predictions = list(csv.DictReader(io.StringIO(csv_table(run.evaluation, "predictions"))))
    assert predictions[0]["monologue"].startswith("'=m")
    assert predictions[0]["object"].startswith("'@o")
    assert float(predictions[0]["csf_uniform_I"]) >= 0


def test_engine_output_files_of_a_run_are_neutralised(finished_run, tmp_path):
    from modeling.engine.io import write_outputs

    run = _hostile_run(finished_run)
    write_outputs(run.evaluation, tmp_path)
    for name in ("predictions.csv", "table.csv", "comparisons.csv"):
        _assert_safe((tmp_path / name).read_text(), name)
    rows = list(csv.DictReader((tmp_path / "predictions.csv").open(newline="")))
    assert rows[0]["monologue"].startswith("'=m")
