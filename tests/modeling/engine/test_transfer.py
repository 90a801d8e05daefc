"""Training on one study and testing on another (docs/design.md protocol 2, step 20), API and CLI."""

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from modeling.engine import simulate_study, write_engine_csvs
from modeling.engine.counts import transition_counts
from modeling.engine.evaluation import TRANSFER_MODELS, TrainingSet, evaluate
from modeling.engine.filter import UNIFORM_PRIOR, filter_beliefs, table_from_counts
from modeling.engine.inputs import InputError, parse_inputs
from modeling.engine.study import study_arrays

ROOT = Path(__file__).resolve().parents[3]


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "modeling.engine", *map(str, args)],
        cwd=ROOT,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin", "OPENBLAS_NUM_THREADS": "1"},
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.fixture(scope="module")
def studies():
    train = simulate_study(seed=1, n_monologues=3, n_utterances=3, n_objects=4, n_participants=240)
    other = simulate_study(seed=2, n_monologues=2, n_utterances=4, n_objects=3, n_participants=120)
    test = simulate_study(seed=3, n_monologues=2, n_utterances=3, n_objects=3, n_participants=90)
    return train, other, test


def training(study, name):
    return TrainingSet(study.linguistic, study.responses, name=name, fingerprint=f"fp-{name}")


def test_transfer_trains_every_csf_on_the_training_sets(studies):
    train, other, test = studies
    result = evaluate(
        test.linguistic,
        test.responses,
        bootstrap=0,
        train=[training(train, "a"), training(other, "b")],
    ).to_dict()
    assert result["models"] == list(TRANSFER_MODELS)
    assert TRANSFER_MODELS[5:] == ("csf_ml", "csf_uniform_loo", "csf_informed_loo", "csf_ml_loo")
    n = len(TRANSFER_MODELS)
    assert len(result["comparisons"]) == n * (n - 1) // 2
    assert [t["name"] for t in result["options"]["train"]] == ["a", "b"]
    assert result["options"]["train"][0]["fingerprint"] == "fp-a"

    # The table: counts of step 4 summed over the training sets (their ids never meet).
    counts = 0
    for study in (train, other):
        arrays = study_arrays(*parse_inputs(study.linguistic, study.responses))
        counts = counts + transition_counts(arrays.histograms.astype(float), arrays.p_l)
    np.testing.assert_allclose(result["counts"], counts)
    table = table_from_counts(counts)
    np.testing.assert_allclose(result["table"], table)
    assert set(result["log_likelihood"]) == {"csf_uniform", "csf_informed", "csf_ml"}

    # csf_uniform predicts the test study with that one table, without folds.
    test_arrays = study_arrays(*parse_inputs(test.linguistic, test.responses))
    record = result["predictions"][0]
    m, o = 0, test_arrays.objects.index(record["object"])
    belief = filter_beliefs(table, test_arrays.p_l[m, :, o][None], np.asarray(UNIFORM_PRIOR))
    expected = belief[0, record["utterance"] - 1]
    assert record["beliefs"]["csf_uniform"] == pytest.approx(expected.tolist())

    # The *_loo models are the test study's own leave-one-out models.
    alone = evaluate(test.linguistic, test.responses, bootstrap=0).to_dict()
    for a, b in zip(result["predictions"], alone["predictions"], strict=True):
        for model in ("csf_uniform", "csf_informed", "csf_ml"):
            assert a["beliefs"][f"{model}_loo"] == pytest.approx(b["beliefs"][model])
        assert a["predicted"]["fsm"] == b["predicted"]["fsm"]


def test_a_bad_training_set_names_its_source(studies):
    train, _, test = studies
    broken = train.linguistic.copy()
    broken.loc[3, "N"] = 2.0
    with pytest.raises(InputError) as error:
        evaluate(
            test.linguistic,
            test.responses,
            bootstrap=0,
            train=[TrainingSet(broken, train.responses, name="pilot", fingerprint="x")],
        )
    assert any(p.startswith("pilot:linguistic:5:") for p in error.value.problems)


@pytest.fixture(scope="module")
def files(tmp_path_factory, studies):
    train, other, test = studies
    folder = tmp_path_factory.mktemp("transfer")
    paths = {}
    for name, study in (("train", train), ("other", other), ("test", test)):
        paths[name] = write_engine_csvs(study.linguistic, study.responses, folder / name)
    return paths


def sha256(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def test_cli_trains_on_other_studies(tmp_path, files):
    (train_l, train_r), (other_l, other_r), (test_l, test_r) = (
        files["train"], files["other"], files["test"]
    )  # fmt: skip
    result = run(
        "evaluate",
        "--train-linguistic", train_l, "--train-responses", train_r,
        "--train-linguistic", other_l, "--train-responses", other_r,
        "--linguistic", test_l, "--responses", test_r,
        "--out", tmp_path / "out", "--bootstrap", 0, "--ml-alpha", 0.5,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "csf_ml_loo" in result.stdout
    evaluation = json.loads((tmp_path / "out" / "evaluation.json").read_text())
    assert evaluation["models"] == list(TRANSFER_MODELS)
    options = evaluation["options"]
    assert options["protocol"] == 2 and options["ml_alpha"] == 0.5
    first, second = options["train"]
    assert first["linguistic_sha256"] == sha256(train_l)
    assert first["responses_sha256"] == sha256(train_r)
    assert second["linguistic_sha256"] == sha256(other_l)
    assert first["fingerprint"] != second["fingerprint"] and len(first["fingerprint"]) == 64
    assert str(train_l) in first["name"]
    assert "Trained on" in (tmp_path / "out" / "report.md").read_text()


def test_cli_bad_training_file_exits_2_naming_file_and_line(tmp_path, files):
    (train_l, train_r), (test_l, test_r) = files["train"], files["test"]
    lines = Path(train_r).read_text().splitlines()
    lines[3] = lines[3].replace(lines[3].split(",")[2], "99", 1)  # a prefix beyond the monologue
    bad = tmp_path / "bad_responses.csv"
    bad.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"
    result = run(
        "evaluate",
        "--train-linguistic", train_l, "--train-responses", bad,
        "--linguistic", test_l, "--responses", test_r, "--out", out,
    )  # fmt: skip
    assert result.returncode == 2
    assert f"{bad}:4:" in result.stderr
    assert not out.exists()


def test_cli_unpaired_training_files_exit_2(tmp_path, files):
    (train_l, _), (test_l, test_r) = files["train"], files["test"]
    result = run(
        "evaluate",
        "--train-linguistic", train_l,
        "--linguistic", test_l, "--responses", test_r, "--out", tmp_path / "out",
    )  # fmt: skip
    assert result.returncode == 2
    assert "in pairs" in result.stderr
    assert not (tmp_path / "out").exists()
