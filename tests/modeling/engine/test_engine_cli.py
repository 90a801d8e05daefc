"""The command line: a good run writes every file; bad input exits 2 and writes nothing."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from modeling.engine import simulate_study, write_engine_csvs
from modeling.engine.cli import main

ROOT = Path(__file__).resolve().parents[3]
OUTPUTS = {"evaluation.json", "predictions.csv", "table.csv", "comparisons.csv", "report.md"}


def run(*args, cwd=ROOT):
    return subprocess.run(
        [sys.executable, "-m", "modeling.engine", *map(str, args)],
        cwd=cwd,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    folder = tmp_path_factory.mktemp("good")
    study = simulate_study(seed=0, n_participants=80, n_monologues=2, n_utterances=3, n_objects=3)
    linguistic, responses = write_engine_csvs(study.linguistic, study.responses, folder)
    return linguistic.read_text(), responses.read_text()


def test_evaluate_writes_the_outputs_and_prints_accuracy(tmp_path, good):
    (tmp_path / "L.csv").write_text(good[0])
    (tmp_path / "R.csv").write_text(good[1])
    result = run(
        "evaluate",
        "--linguistic",
        tmp_path / "L.csv",
        "--responses",
        tmp_path / "R.csv",
        "--out",
        tmp_path / "out",
        "--seed",
        3,
        "--alpha",
        0.5,
        "--fsm",
        "D",
        "--q1-only",
        "exclude",
        "--bootstrap",
        50,
    )
    assert result.returncode == 0, result.stderr
    assert "csf_uniform" in result.stdout and "always_f" in result.stdout
    assert {p.name for p in (tmp_path / "out").iterdir()} == OUTPUTS
    evaluation = json.loads((tmp_path / "out" / "evaluation.json").read_text())
    assert evaluation["schema"] == "givenness.evaluation/1"
    assert evaluation["options"] == {
        "protocol": 2,
        "seed": 3,
        "alpha": 0.5,
        "fsm": "D",
        "q1_only": "exclude",
        "bootstrap": 50,
        "epsilon": 0.01,
        "ml_alpha": 0.0,
    }
    for key in (
        "models",
        "predictions",
        "accuracy",
        "comparisons",
        "table",
        "counts",
        "n_participants",
        "n_excluded",
        "options",
    ):
        assert key in evaluation
    assert "## McNemar tests" in (tmp_path / "out" / "report.md").read_text()


def test_simulate_writes_two_csvs(tmp_path):
    result = run("simulate", "--out", tmp_path, "--seed", 2, "--participants", 40)
    assert result.returncode == 0, result.stderr
    assert {p.name for p in tmp_path.iterdir()} == {"linguistic.csv", "responses.csv"}
    assert len((tmp_path / "responses.csv").read_text().splitlines()) == 41


def _edit(text, line, old, new):
    lines = text.splitlines()
    assert old in lines[line - 1], (line, lines[line - 1])
    lines[line - 1] = lines[line - 1].replace(old, new, 1)
    return "\n".join(lines) + "\n"


def _set_probabilities(text, line, values):
    lines = text.splitlines()
    lines[line - 1] = ",".join(lines[line - 1].split(",")[:3]) + "," + values
    return "\n".join(lines) + "\n"


def _append_field(text, line):
    lines = text.splitlines()
    lines[line - 1] += ",extra"
    return "\n".join(lines) + "\n"


def _drop_line(text, line):
    lines = text.splitlines()
    del lines[line - 1]
    return "\n".join(lines) + "\n"


def _bad_cases(ling, resp):
    """Yield (name, linguistic text, responses text, expected message fragment)."""
    header_r = resp.splitlines()[0]
    first_r = resp.splitlines()[1].split(",")
    yield "missing column", ling.replace(",T\n", "\n", 1), resp, "L.csv:1: missing column 'T'"
    yield (
        "missing column in responses",
        ling,
        resp.replace("attention_passed", "attention", 1),
        "R.csv:1: missing column 'attention_passed'",
    )
    yield (
        "unknown object in q1",
        ling,
        _edit(resp, 2, f",{first_r[3]},", ",ghost,"),
        ("R.csv:2: q1 names unknown object 'ghost'"),
    )
    yield (
        "unknown object in q2",
        ling,
        header_r + "\n" + "px,m1,1,o1,o1;ghost,true\n" + "\n".join(resp.splitlines()[1:]) + "\n",
        "R.csv:2: q2 names unknown object 'ghost'",
    )
    yield (
        "prefix out of range",
        ling,
        header_r + "\npx,m1,9,o1,o1,true\n" + "\n".join(resp.splitlines()[1:]) + "\n",
        "R.csv:2: prefix 9 out of range 1..3 for monologue 'm1'",
    )
    yield (
        "probabilities not summing to 1",
        _set_probabilities(ling, 2, "0.5,1.0,0.0"),
        resp,
        "L.csv:2: N + M + T = 1.5, not 1",
    )
    yield "incomplete linguistic table", _drop_line(ling, 3), resp, ("has no row for object(s)")
    yield (
        "non-numeric value",
        _set_probabilities(ling, 2, "abc,0,1"),
        resp,
        "L.csv:2: N 'abc' is not a number",
    )
    yield "empty file", "", resp, "L.csv:1: file is empty"
    yield "header only", ling.splitlines()[0] + "\n", resp, "L.csv:2: no data rows"
    dup = resp.splitlines()[1]
    yield (
        "duplicate participant",
        ling,
        resp + dup + "\n",
        f"R.csv:{len(resp.splitlines()) + 1}: duplicate participant '{dup.split(',')[0]}' "
        "(first on line 2)",
    )
    yield (
        "non-integer prefix",
        ling,
        _edit(resp, 2, f",{first_r[2]},", ",two,"),
        ("R.csv:2: prefix 'two' is not an integer"),
    )
    yield (
        "bad attention flag",
        ling,
        _edit(resp, 2, f",{first_r[5]}", ",maybe"),
        ("R.csv:2: attention_passed 'maybe' is not true/false/1/0"),
    )
    yield (
        "wrong field count",
        ling,
        _append_field(resp, 3),
        ("R.csv:3: expected 6 fields, found 7"),
    )
    yield "utterance gap", ling.replace("m1,3,", "m1,4,"), resp, "no rows for utterance(s) 3"


def test_every_bad_input_exits_2_names_file_and_line_and_writes_nothing(
    tmp_path, good, monkeypatch, capsys
):
    # In-process through the CLI's main(), so fifteen cases cost one interpreter start; the
    # subprocess tests around this one check the real `python -m modeling.engine` exit path.
    cases = list(_bad_cases(*good))
    assert len(cases) == 15
    for name, ling, resp, message in cases:
        folder = tmp_path / name.replace(" ", "_")
        folder.mkdir()
        (folder / "L.csv").write_text(ling)
        (folder / "R.csv").write_text(resp)
        monkeypatch.chdir(folder)
        status = main(["evaluate", "--linguistic", "L.csv", "--responses", "R.csv", "--out", "out"])
        out, err = capsys.readouterr()
        assert status == 2, (name, err)
        assert message in err, (name, err)
        assert all(line.startswith(("L.csv:", "R.csv:")) for line in err.splitlines())
        assert out == ""
        assert not (folder / "out").exists(), name


def test_bad_input_through_python_m_exits_2(tmp_path, good):
    (tmp_path / "L.csv").write_text(good[0])
    (tmp_path / "R.csv").write_text(good[1].replace("attention_passed", "attention", 1))
    result = run(
        "evaluate",
        "--linguistic",
        "L.csv",
        "--responses",
        "R.csv",
        "--out",
        "out",
        cwd=tmp_path,
    )
    assert result.returncode == 2
    assert result.stderr == "R.csv:1: missing column 'attention_passed'\n"
    assert not (tmp_path / "out").exists()


def test_missing_file_exits_2(tmp_path, capsys):
    status = main(
        [
            "evaluate",
            "--linguistic",
            str(tmp_path / "none.csv"),
            "--responses",
            str(tmp_path / "no.csv"),
            "--out",
            str(tmp_path / "out"),
        ]
    )
    assert status == 2
    assert len(capsys.readouterr().err.splitlines()) == 2
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["evaluate", "--bootstrap", "99999999999999"],
            "argument --bootstrap: must be a whole number from 0 to 100000, not '99999999999999'",
        ),
        (["evaluate", "--seed", "-1"], "argument --seed: must be a whole number from 0 to"),
        (["evaluate", "--alpha", "inf"], "argument --alpha: must be a number from 0 to 1e+06"),
        (["evaluate", "--epsilon", "0.7"], "argument --epsilon: must be a number from 0 to 0.5"),
        (["evaluate", "--ml-alpha", "nan"], "argument --ml-alpha: must be a number from 0 to"),
        (["plan", "--replicates", "10**9"], "argument --replicates: must be a whole number"),
        (["plan", "--grid", ",".join(map(str, range(1, 52)))], "at most 50 sizes, not 51"),
        (["plan", "--noise", "-0.1"], "argument --noise: must be a number from 0 to 1"),
        (["plan", "--monologues", "0"], "argument --monologues: must be a whole number from 1"),
        (["plan", "--repeat-monologues", "1000"], "argument --repeat-monologues: must be"),
        (["simulate", "--participants", "0"], "argument --participants: must be a whole number"),
        (["simulate", "--objects", "1001"], "argument --objects: must be a whole number from 1"),
        (["simulate", "--attention-fail-rate", "2"], "argument --attention-fail-rate: must be"),
        (["bench", "--participants", "10**12"], "argument --participants: must be a whole number"),
    ],
    ids=lambda value: value[0] if isinstance(value, list) and len(value) > 1 else None,
)
def test_every_numeric_option_is_bounded(tmp_path, capsys, args, message):
    command, *options = args
    required = {
        "evaluate": ["--linguistic", "L.csv", "--responses", "R.csv", "--out", str(tmp_path)],
        "plan": ["--out", str(tmp_path)],
        "simulate": ["--out", str(tmp_path)],
        "bench": [],
    }[command]
    with pytest.raises(SystemExit) as exit_:
        main([command, *required, *options])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert message in err.splitlines()[-1], err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_a_simulation_too_large_for_memory_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    args = ["simulate", "--out", str(out), "--participants", "1000000", "--monologues", "1000"]
    assert main(args) == 2
    assert capsys.readouterr().err == (
        "error: --participants x --monologues x --utterances is 4,000,000,000 answers; "
        "at most 100,000,000 are simulated\n"
    )
    assert not out.exists()


def test_an_absurd_bootstrap_through_python_m_exits_2_without_a_traceback(tmp_path, good):
    (tmp_path / "L.csv").write_text(good[0])
    (tmp_path / "R.csv").write_text(good[1])
    result = run(
        "evaluate",
        "--linguistic",
        "L.csv",
        "--responses",
        "R.csv",
        "--out",
        "out",
        "--bootstrap",
        "99999999999999",
        cwd=tmp_path,
    )
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert result.stderr.splitlines()[-1].endswith(
        "error: argument --bootstrap: must be a whole number from 0 to 100000, not '99999999999999'"
    )
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("command", ["evaluate", "plan", "simulate"])
def test_an_unwritable_out_is_one_line_and_exit_2(tmp_path, good, capsys, command):
    (tmp_path / "L.csv").write_text(good[0])
    (tmp_path / "R.csv").write_text(good[1])
    (tmp_path / "a-file").write_text("not a folder")
    out = str(tmp_path / "a-file" / "out")
    args = {
        "evaluate": [
            "--linguistic",
            str(tmp_path / "L.csv"),
            "--responses",
            str(tmp_path / "R.csv"),
            "--bootstrap",
            "0",
        ],
        "plan": ["--grid", "2", "--replicates", "1"],
        "simulate": ["--participants", "5"],
    }[command]
    assert main([command, "--out", out, *args]) == 2
    assert capsys.readouterr().err == f"error: --out {out}: cannot write (Not a directory)\n"
    assert (tmp_path / "a-file").read_text() == "not a folder"
