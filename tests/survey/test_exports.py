"""Exports (wide, events, responses.csv), the responses table, imports and the dashboard."""

import csv
import io

import pandas as pd
import pytest
from django.core.management import call_command
from django.urls import reverse
from django.utils import timezone

from survey.errors import ImportProblems
from survey.models import Event, Participant
from survey.selectors.exports import responses_table
from survey.services.imports import participants_import
from tests.factories import AnnotatorFactory
from tests.survey.factories import Walker, prolific_codes

pytestmark = pytest.mark.django_db


def completed(study, n=3, **kwargs):
    prolific_codes(study)
    walkers = []
    for i in range(n):
        walker = Walker(study)
        walker.complete(f"?PROLIFIC_PID=pid{i}", passed=i != 1)
        walkers.append(walker)
    return walkers


def test_responses_table_has_the_engine_shape(demo_study, client, researcher):
    completed(demo_study)
    Walker(demo_study).consent()  # unfinished: not in the table
    frame = responses_table(study=demo_study)
    assert list(frame.columns) == [
        "participant",
        "monologue",
        "prefix",
        "q1",
        "q2",
        "attention_passed",
    ]
    assert len(frame) == 3
    assert frame["attention_passed"].tolist() == [True, False, True]
    assert set(frame["q1"]) == {"tube-1"}
    assert set(frame["q2"]) == {"tube-1;tube-2"}
    assert frame["prefix"].between(1, 4).all()


def test_test_runs_are_never_in_the_responses(demo_study):
    completed(demo_study, 1)
    Participant.objects.update(is_test=True)
    assert responses_table(study=demo_study).empty


def test_exports_parse_back(demo_study, client, researcher):
    walkers = completed(demo_study, 2)
    client.force_login(researcher)
    wide = client.get(reverse("survey:export", args=[demo_study.slug, "participants"]))
    assert wide.status_code == 200 and wide["Content-Type"].startswith("text/csv")
    rows = list(csv.DictReader(io.StringIO(wide.content.decode())))
    assert len(rows) == 2
    assert rows[0]["worker_id"] == "pid0" and rows[0]["state"] == "completed"
    assert rows[0]["q2"] == "tube-1;tube-2" and rows[0]["attention_passed"] == "true"
    assert rows[1]["attention_passed"] == "false"
    assert rows[0]["entered_completed"]
    responses = client.get(reverse("survey:export", args=[demo_study.slug, "responses"]))
    frame = pd.read_csv(io.StringIO(responses.content.decode()), keep_default_na=False)
    assert frame.to_dict("records") == [
        {**row, "prefix": int(row["prefix"])}
        for row in responses_table(study=demo_study).to_dict("records")
    ]
    participant = walkers[0].participant
    Event.objects.create(
        participant=participant,
        step="listen",
        kind="ended",
        utterance=1,
        value=2.5,
        client_ms=10,
        server_at=timezone.now(),
    )
    events = client.get(reverse("survey:export", args=[demo_study.slug, "events"]))
    event_rows = list(csv.DictReader(io.StringIO(events.content.decode())))
    assert event_rows == [
        {
            "participant": f"P{participant.pk}",
            "step": "listen",
            "kind": "ended",
            "question": "",
            "object": "",
            "utterance": "1",
            "value": "2.5",
            "client_ms": "10.0",
            "server_at": event_rows[0]["server_at"],
        }
    ]
    wide = list(
        csv.DictReader(
            io.StringIO(
                client.get(
                    reverse("survey:export", args=[demo_study.slug, "participants"])
                ).content.decode()
            )
        )
    )
    assert wide[0]["seconds_played"] == "2.5" and wide[0]["utterances_ended"] == "1"


def test_export_command_writes_the_file(demo_study, tmp_path):
    completed(demo_study, 1)
    out = tmp_path / "responses.csv"
    call_command(
        "survey_export", demo_study.slug, "responses", "--out", str(out), stderr=io.StringIO()
    )
    frame = pd.read_csv(out)
    assert len(frame) == 1 and frame.loc[0, "monologue"].startswith("m")


def test_export_command_unknown_study(db):
    from django.core.management.base import CommandError

    with pytest.raises(CommandError, match="No study"):
        call_command("survey_export", "nope", "responses")


def test_import_stores_flagged_participants(demo_study):
    rows = [
        {
            "participant": "x1",
            "monologue": "m1",
            "prefix": "2",
            "q1": "tube-1",
            "q2": "tube-1;box",
            "attention_passed": "true",
        },
        {
            "participant": "x2",
            "monologue": "m4",
            "prefix": 4,
            "q1": "",
            "q2": "",
            "attention_passed": "0",
        },
    ]
    assert participants_import(study=demo_study, rows=rows) == 2
    frame = responses_table(study=demo_study)
    assert frame.to_dict("records") == [
        {
            "participant": "x1",
            "monologue": "m1",
            "prefix": 2,
            "q1": "tube-1",
            "q2": "tube-1;box",
            "attention_passed": True,
        },
        {
            "participant": "x2",
            "monologue": "m4",
            "prefix": 4,
            "q1": "",
            "q2": "",
            "attention_passed": False,
        },
    ]
    assert Participant.objects.filter(is_imported=True).count() == 2


@pytest.mark.parametrize(
    ("row", "message"),
    [
        ({"monologue": "m9"}, "unknown monologue 'm9'"),
        ({"prefix": "5"}, "prefix 5 out of range 1..4"),
        ({"prefix": "0"}, "prefix 0 out of range"),
        ({"prefix": "two"}, "is not an integer"),
        ({"q1": "ufo"}, "q1 names unknown object 'ufo'"),
        ({"q2": "tube-1;ghost"}, "q2 names unknown object 'ghost'"),
        ({"q2": "tube-1;tube-1"}, "q2 lists object 'tube-1' twice"),
        ({"attention_passed": "maybe"}, "attention_passed 'maybe' is not true/false/1/0"),
        ({"participant": ""}, "empty participant"),
        ({"participant": "x" * 101}, "responses.csv:3: participant is longer than 100 characters"),
        ({"participant": "b\x00"}, "responses.csv:3: participant 'b\\x00' contains a NUL"),
        ({"monologue": "m1\x00"}, "responses.csv:3: unknown monologue 'm1\\x00'"),
        ({"q1": "box\x00"}, "responses.csv:3: q1 names unknown object 'box\\x00'"),
        ({"q2": "box;" + "t" * 300}, "responses.csv:3: q2 names unknown object 'tttt"),
        ({"prefix": "9" * 5000}, "responses.csv:3: prefix '99999"),
        ({"prefix": "1" + "0" * 40}, "responses.csv:3: prefix 1" + "0" * 40 + " out of range"),
        ({"question_order": "q3-first"}, "question_order 'q3-first' is not q1-first or q2-first"),
    ],
)
def test_import_validation_writes_nothing(demo_study, row, message):
    good = {
        "participant": "a",
        "monologue": "m1",
        "prefix": "1",
        "q1": "box",
        "q2": "box",
        "attention_passed": "true",
    }
    rows = [good, {**good, "participant": "b", **row}]
    with pytest.raises(ImportProblems) as error:
        participants_import(study=demo_study, rows=rows)
    assert any(message in problem for problem in error.value.problems), error.value.problems
    assert Participant.objects.count() == 0


def test_import_duplicates_are_refused(demo_study):
    row = {
        "participant": "a",
        "monologue": "m1",
        "prefix": "1",
        "q1": "box",
        "q2": "box",
        "attention_passed": "1",
    }
    with pytest.raises(ImportProblems, match="duplicate participant 'a'"):
        participants_import(study=demo_study, rows=[row, row])
    participants_import(study=demo_study, rows=[row])
    with pytest.raises(ImportProblems, match="already in this study"):
        participants_import(study=demo_study, rows=[row])
    assert Participant.objects.count() == 1


@pytest.mark.parametrize("name", ["dashboard", "test-run", "export"])
def test_researcher_pages_need_a_researcher(demo_study, client, name):
    args = [demo_study.slug] + (["responses"] if name == "export" else [])
    url = reverse(f"survey:{name}", args=args)
    anonymous = client.get(url)
    assert anonymous.status_code == 302 and "/accounts/login/" in anonymous["Location"]
    client.force_login(AnnotatorFactory())
    assert client.get(url).status_code == 403  # signed in without the role: the 403 page
    walker = Walker(demo_study)
    walker.consent()
    assert walker.client.get(url).status_code == 302  # a participant is no researcher


def test_dashboard_counts_cells(demo_study, client, researcher):
    completed(demo_study, 3)
    Walker(demo_study).consent()
    client.force_login(researcher)
    page = client.get(reverse("survey:dashboard", args=[demo_study.slug]))
    assert page.status_code == 200
    text = page.content.decode()
    assert "Test run" in text and "participants.csv" in text
    data = page.context["data"]
    assert data["totals"]["valid"] == 2
    assert data["totals"]["excluded"] == 1
    assert data["totals"]["in_progress"] == 1
    assert data["totals"]["target"] == 160
    assert data["exclusion_reasons"] == [("Failed the attention check (scene not recognised)", 1)]
    fragment = client.get(reverse("survey:dashboard", args=[demo_study.slug]) + "?fragment=1")
    assert "<h1>" not in fragment.content.decode() and "Total" in fragment.content.decode()


def test_unknown_export_is_404(demo_study, client, researcher):
    client.force_login(researcher)
    assert (
        client.get(reverse("survey:export", args=[demo_study.slug, "secrets"])).status_code == 404
    )


def test_import_accepts_a_dataframe_read_by_pandas(demo_study, tmp_path):
    source = tmp_path / "responses.csv"
    source.write_text(
        "participant,monologue,prefix,q1,q2,attention_passed\n"
        "d1,m1,1,,,true\nd2,m2,2,box,box;tube-2,false\n"
    )
    frame = pd.read_csv(source)  # empty cells become NaN, booleans become bool
    assert participants_import(study=demo_study, rows=frame.to_dict("records")) == 2
    table = responses_table(study=demo_study)
    assert table["q1"].tolist() == ["", "box"]
    assert table["q2"].tolist() == ["", "tube-2;box"]
    assert table["attention_passed"].tolist() == [True, False]
