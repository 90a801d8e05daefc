"""participants_import and survey_import: columns, lines of the file, counterbalanced cells."""

from collections import Counter

import pytest
from django.core.management import call_command
from django.core.management.base import CommandError
from django.utils import timezone

from survey.errors import ImportProblems
from survey.models import Cell, Participant
from survey.selectors.dashboard import cell_loads
from survey.services.imports import participants_import
from tests.survey.factories import SurveySettingsFactory
from tests.survey.test_assignment import join

pytestmark = pytest.mark.django_db

HEADER = "participant,monologue,prefix,q1,q2,attention_passed"
GOOD = {
    "participant": "a",
    "monologue": "m1",
    "prefix": "1",
    "q1": "box",
    "q2": "box",
    "attention_passed": "true",
}


def test_a_missing_column_is_named_once(demo_study):
    row = {key: value for key, value in GOOD.items() if key != "q2"}
    with pytest.raises(ImportProblems) as error:
        participants_import(study=demo_study, rows=[row, row], source="in.csv")
    assert error.value.problems == ["in.csv:1: missing column 'q2'"]


def test_the_command_names_the_file_and_line_of_every_problem(demo_study, tmp_path):
    source = tmp_path / "responses.csv"
    long_id = "x" * 101
    source.write_text(
        f"{HEADER}\n"
        "r1,m1,1,box,box,true\n"
        "\n"  # a blank line: the lines below keep their numbers in the file
        f"{long_id},m1,1,box,box,true\n"
        '"r\x003",m1,1,box,box,true\n'
        "r4,m1,1,ghost,box,true\n"
    )
    with pytest.raises(CommandError) as error:
        call_command("survey_import", demo_study.slug, str(source))
    assert str(error.value).splitlines() == [
        "Nothing was imported:",
        f"{source}:4: participant is longer than 100 characters",
        f"{source}:5: participant 'r\\x003' contains a NUL character",
        f"{source}:6: q1 names unknown object 'ghost'",
    ]
    assert Participant.objects.count() == 0


@pytest.mark.parametrize(
    ("content", "fault"),
    [
        (b"participant,monologue\nr1,m1\n", ":1: missing column 'prefix'"),
        (HEADER.encode() + b"\n\xe9,m1,1,box,box,true\n", ":1: not UTF-8 text"),
        (HEADER.encode() + b"\nr1,m1,1\n", ":2: expected 6 fields, found 3"),
        (b"", ":1: file is empty"),
    ],
)
def test_the_command_reports_a_malformed_file_without_a_traceback(
    demo_study, tmp_path, content, fault
):
    source = tmp_path / "responses.csv"
    source.write_bytes(content)
    with pytest.raises(CommandError) as error:
        call_command("survey_import", demo_study.slug, str(source))
    assert f"{source}{fault}" in str(error.value)
    assert Participant.objects.count() == 0


def test_a_counterbalanced_import_fills_the_order_cells_evenly(demo_study):
    SurveySettingsFactory(study=demo_study, counterbalance_order=True)
    # Interleaved, so that an order alternating from row to row would not balance the cells.
    rows = [
        {**GOOD, "participant": f"p{n}-{m}-{p}", "monologue": m, "prefix": str(p)}
        for n in range(3)
        for m in ("m1", "m2", "m3", "m4")
        for p in (1, 2, 3, 4)
    ]
    assert participants_import(study=demo_study, rows=rows) == 48
    cells = list(Cell.objects.filter(study=demo_study, active=True))
    assert len(cells) == 32
    for participant in Participant.objects.select_related("cell__monologue"):
        _, m, p = participant.worker_id.split("-")
        assert (participant.cell.monologue.slug, participant.cell.prefix) == (m, int(p))
        assert participant.question_order == participant.cell.question_order
    counts = Counter(Participant.objects.values_list("cell", flat=True))
    # Three per monologue and prefix: two in one order's cell, one in the other's.
    by_key = Counter()
    for cell in cells:
        assert counts[cell.pk] in (1, 2)
        by_key[(cell.monologue_id, cell.prefix)] += counts[cell.pk]
    assert set(by_key.values()) == {3}
    assert sorted(Counter(counts.values()).items()) == [(1, 16), (2, 16)]
    # Live assignment afterwards fills the emptiest cells first: the 16 with one participant.
    emptiest = {cell.pk for cell in cells if counts[cell.pk] == 1}
    live = join(demo_study, 16)
    assert {participant.cell_id for participant in live} == emptiest
    assert set(cell_loads(study=demo_study, now=timezone.now()).values()) == {2}


def test_excluded_rows_do_not_count_towards_the_balance(demo_study):
    SurveySettingsFactory(study=demo_study, counterbalance_order=True)
    rows = [
        {**GOOD, "participant": "v1"},
        {**GOOD, "participant": "x1", "attention_passed": "false"},
        {**GOOD, "participant": "v2"},
    ]
    participants_import(study=demo_study, rows=rows)
    order = dict(Participant.objects.values_list("worker_id", "cell__question_order"))
    # v1 fills q1-first; x1 (excluded) goes to the other, still empty of valid ones; so does v2.
    assert order == {"v1": "q1-first", "x1": "q2-first", "v2": "q2-first"}


def test_a_given_question_order_picks_its_cell(demo_study):
    SurveySettingsFactory(study=demo_study, counterbalance_order=True)
    rows = [{**GOOD, "participant": f"o{n}", "question_order": "q2-first"} for n in range(3)]
    participants_import(study=demo_study, rows=rows)
    assert set(Participant.objects.values_list("question_order", "cell__question_order")) == {
        ("q2-first", "q2-first")
    }


def test_without_counterbalancing_the_order_is_recorded_and_the_cell_is_shared(demo_study):
    rows = [
        {**GOOD, "participant": "o1", "question_order": "q2-first"},
        {**GOOD, "participant": "o2"},
        {**GOOD, "participant": "o3"},
    ]
    participants_import(study=demo_study, rows=rows)
    participants = Participant.objects.order_by("worker_id")
    assert len({p.cell_id for p in participants}) == 1
    assert participants.get(worker_id="o1").question_order == "q2-first"
    assert {p.question_order for p in participants} == {"q1-first", "q2-first"}


def test_rows_of_a_monologue_without_an_active_cell_are_reported(demo_study):
    participants_import(study=demo_study, rows=[GOOD])
    Cell.objects.filter(study=demo_study, monologue__slug="m2").update(active=False)
    rows = [{**GOOD, "participant": "b", "monologue": "m2"}]
    with pytest.raises(ImportProblems) as error:
        participants_import(study=demo_study, rows=rows)
    assert error.value.problems == ["responses.csv:2: the study has no active cell m2 prefix 1"]
    assert Participant.objects.count() == 1
