"""Spreadsheet-safe cells: the neutralise rule, its inverse, and the engine's files through both."""

import csv
import io
import json
import random

import pandas as pd
import pytest

from modeling.engine.cells import (
    FORMULA_STARTS,
    frame_csv,
    neutralise,
    neutralise_frame,
    read_dicts,
    restore,
    write_rows,
)
from modeling.engine.evaluation import evaluate
from modeling.engine.io import read_linguistic, read_responses, write_engine_csvs, write_outputs
from modeling.engine.simulate import simulate_study

# OWASP's CSV injection page: cells beginning with these characters are run as formulas.
HOSTILE = [
    '=HYPERLINK("http://x","y")',
    "+1+cmd|' /C calc'!A0",
    "-2+3+cmd|' /C calc'!A0",
    "@SUM(1+1)*cmd|' /C calc'!A0",
    "\t=1+1",
    "\r=1+1",
    "-3",
]


@pytest.mark.parametrize(
    ("value", "written"),
    [
        ("=1+1", "'=1+1"),
        ("+1", "'+1"),
        ("-3", "'-3"),
        ("@x", "'@x"),
        ("\tx", "'\tx"),
        ("\rx", "'\rx"),
        ("'=x", "''=x"),  # one more apostrophe, so that restore gives back the apostrophe
        ("''-x", "'''-x"),
        ("'x", "'x"),  # no formula after the apostrophes: as it is
        ("x=1", "x=1"),
        ("", ""),
        ("tube-1", "tube-1"),
        (-0.5, -0.5),  # numbers are numbers, whatever their sign
        (-3, -3),
        (True, True),
        (None, None),
    ],
)
def test_neutralise_prefixes_text_a_spreadsheet_would_run(value, written):
    assert neutralise(value) == written
    assert restore(neutralise(value)) == value


def test_restore_inverts_neutralise_on_any_text():
    rng = random.Random(12)
    alphabet = FORMULA_STARTS + "'a;,\" 0"
    for _ in range(5000):
        text = "".join(rng.choice(alphabet) for _ in range(rng.randint(0, 6)))
        written = neutralise(text)
        assert restore(written) == text
        assert not written or written[0] not in FORMULA_STARTS


def test_frames_neutralise_text_columns_only():
    frame = pd.DataFrame(
        {"id": ["=x", "-3", "ok"], "value": [-0.5, 1.0, -2.0], "n": [-1, 2, 3], "flag": [True] * 3}
    )
    out = neutralise_frame(frame)
    assert out["id"].tolist() == ["'=x", "'-3", "ok"]
    assert out["value"].tolist() == [-0.5, 1.0, -2.0] and out["n"].tolist() == [-1, 2, 3]
    assert frame["id"].tolist() == ["=x", "-3", "ok"]  # the caller's frame is left alone
    mixed = pd.DataFrame({"cell": [-1, "=y", None, -0.5, "-z", "ok"]}, dtype=object)
    assert neutralise_frame(mixed)["cell"].tolist() == [-1, "'=y", None, -0.5, "'-z", "ok"]
    safe = pd.DataFrame({"id": ["a", "b"], "value": [-0.5, 1.0]})
    assert neutralise_frame(safe) is safe
    rows = list(csv.reader(io.StringIO(frame_csv(frame))))
    assert rows[1] == ["'=x", "-0.5", "-1", "True"]


def test_write_rows_and_read_dicts_round_trip():
    stream = io.StringIO()
    n = write_rows(stream, ["id", "x"], [[h, -1.5] for h in HOSTILE], lineterminator="\n")
    assert n == len(HOSTILE)
    raw = list(csv.reader(io.StringIO(stream.getvalue())))
    assert [row[0][0] for row in raw[1:]] == ["'"] * len(HOSTILE)
    assert {row[1] for row in raw[1:]} == {"-1.5"}
    back = read_dicts(io.StringIO(stream.getvalue()))
    assert [row["id"] for row in back] == HOSTILE


def test_a_carriage_return_is_always_quoted():
    """A bare CR would start a new row in a spreadsheet, after the apostrophe: "=..." would run."""
    stream = io.StringIO()
    write_rows(stream, ["id", "x"], [["\r=1+1", 1], ["a\rb", 2]], lineterminator="\n")
    assert stream.getvalue() == 'id,x\n"\'\r=1+1",1\n"a\rb",2\n'
    text = frame_csv(pd.DataFrame({"id": ["\r=1+1", "ok"], "x": [-0.5, 2.0]}), lineterminator="\n")
    assert text == '"id","x"\n"\'\r=1+1",-0.5\n"ok",2.0\n'
    assert frame_csv(pd.DataFrame({"id": ["ok"]}), lineterminator="\n") == "id\nok\n"


def _hostile_study():
    study = simulate_study(n_annotators=1, annotator_noise=0.0, n_participants=40, seed=3)
    monologues = {"m1": "=m1", "m2": "-m2", "m3": "@m3", "m4": "'+m4"}
    objects = {f"o{i}": f"o{i}" for i in range(1, 9)} | {"o1": "=o1", "o2": "+o2", "o3": "-3"}
    linguistic = study.linguistic.assign(
        monologue=study.linguistic["monologue"].map(monologues),
        object=study.linguistic["object"].map(objects),
    )
    responses = study.responses.copy()
    responses["monologue"] = responses["monologue"].map(monologues)
    responses["q1"] = responses["q1"].map(lambda v: objects.get(v, v))
    responses["q2"] = responses["q2"].map(lambda v: ";".join(objects[o] for o in v.split(";") if o))
    hostile = ["=p", "-3", "+1", "@p", "'=p", "''-p", "'p"]
    responses.loc[: len(hostile) - 1, "participant"] = hostile
    return linguistic, responses


@pytest.mark.parametrize("quoted", [False, True])
def test_engine_csvs_neutralise_ids_and_read_back_exactly(tmp_path, quoted):
    linguistic, responses = _hostile_study()
    if quoted:  # a text with a quote takes the reader's exact path instead of pandas' C parser
        responses.loc[len(responses) - 1, "participant"] = 'say "hi"'
    ling_path, resp_path = write_engine_csvs(linguistic, responses, tmp_path)
    written = list(csv.DictReader(resp_path.open(newline="")))
    assert [row["participant"] for row in written[:7]] == [
        "'=p", "'-3", "'+1", "'@p", "''=p", "'''-p", "'p",
    ]  # fmt: skip
    assert all(row["prefix"].isdigit() for row in written)
    first = next(row for row in csv.DictReader(ling_path.open(newline="")))
    assert (first["monologue"], first["object"]) == ("'=m1", "'=o1")
    assert not any(line.startswith(tuple(FORMULA_STARTS)) for line in ling_path.open())
    ling_back, resp_back = read_linguistic(ling_path), read_responses(resp_path)
    assert ling_back["monologue"].tolist() == linguistic["monologue"].tolist()
    assert ling_back["object"].tolist() == linguistic["object"].tolist()
    for column in ("participant", "monologue", "q1", "q2"):
        assert resp_back[column].tolist() == responses[column].astype(str).tolist(), column
    # The evaluation of the files equals the evaluation of the frames they were written from.
    direct = evaluate(linguistic, responses, bootstrap=0).to_dict()
    from_files = evaluate(ling_back, resp_back, bootstrap=0).to_dict()
    assert json.dumps(direct, sort_keys=True) == json.dumps(from_files, sort_keys=True)


def test_engine_outputs_neutralise_ids(tmp_path):
    linguistic, responses = _hostile_study()
    evaluation = evaluate(linguistic, responses, bootstrap=0)
    write_outputs(evaluation, tmp_path)
    predictions = list(csv.DictReader((tmp_path / "predictions.csv").open(newline="")))
    assert {row["monologue"] for row in predictions} == {"'=m1", "'-m2", "'@m3", "''+m4"}
    assert {"'=o1", "'+o2", "'-3", "o4"} <= {row["object"] for row in predictions}
    assert all(float(row["csf_uniform_I"]) >= 0 for row in predictions)
    for name in ("predictions.csv", "table.csv", "comparisons.csv"):
        for row in csv.reader((tmp_path / name).open(newline="")):
            for cell in row:
                assert not cell.startswith(("=", "+", "@", "\t", "\r")), (name, cell)
                if cell.startswith("-"):
                    float(cell)  # a negative number, never text
