"""import_engine_data keeps a data set exactly: the study evaluates as the engine's command line."""

import subprocess
import sys
from io import StringIO
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from django.core.management import CommandError, call_command

from annotator.models import Adjudication
from modeling.engine.io import write_engine_csvs
from modeling.engine.simulate import simulate_study
from modeling.models import ImportedStatus, ModelRun
from modeling.selectors import default_source, engine_tables
from studies.models import Study

ROOT = Path(__file__).resolve().parents[2]


def _run(*args) -> str:
    out = StringIO()
    call_command(*args, stdout=out)
    return out.getvalue()


def _fractional(folder: Path) -> tuple[Path, Path]:
    """Three noisy annotators: means such as 0/0.333/0.667 and ties such as 0.5/0/0.5."""
    study = simulate_study(n_annotators=3, annotator_noise=0.3, n_participants=120, seed=11)
    return write_engine_csvs(study.linguistic, study.responses, folder)


def _empty_cells(folder: Path) -> tuple[Path, Path]:
    """Whole prefixes nobody heard, empty q1 and q2 cells, and rows written by hand as text."""
    study = simulate_study(n_annotators=2, annotator_noise=0.2, n_participants=90, seed=5)
    responses = study.responses.copy()
    responses = responses[~((responses["monologue"] == "m2") & (responses["prefix"] == 3))]
    responses.loc[responses.index[::7], "q1"] = ""
    responses.loc[responses.index[::5], "q2"] = ""
    linguistic_path, responses_path = write_engine_csvs(study.linguistic, responses, folder)
    # Text the engine accepts that no writer of the project writes: the import must keep
    # what the engine reads, not the text.
    text = responses_path.read_text().replace(",true\n", ",1\n").replace(",false\n", ",no\n")
    responses_path.write_text(text)
    frame = pd.read_csv(linguistic_path, dtype=str, keep_default_na=False)
    thirds = frame.index[(frame["N"] == "0.0") & frame["M"].str.startswith("0.333")]
    frame.loc[thirds, ["N", "M", "T"]] = ["0", "0.333", "0.667"]
    frame["utterance"] = frame["utterance"] + ".0"
    frame.to_csv(linguistic_path, index=False)
    return linguistic_path, responses_path


def _ties(folder: Path) -> tuple[Path, Path]:
    """Two people per prefix who disagree (ties in the truth) and 0.5/0.5 linguistic rows."""
    study = simulate_study(n_annotators=2, annotator_noise=0.5, n_participants=32, seed=2)
    responses = study.responses.copy()
    responses["attention_passed"] = True
    return write_engine_csvs(study.linguistic, responses, folder)


@pytest.mark.django_db
@pytest.mark.parametrize("make", [_fractional, _empty_cells, _ties], ids=lambda f: f.__name__)
def test_an_imported_study_evaluates_byte_for_byte_as_the_command_line(tmp_path, make):
    """import_engine_data --create, then evaluate_study --out, equals the engine's evaluate."""
    linguistic, responses = make(tmp_path / "data")
    values = pd.read_csv(linguistic)[["N", "M", "T"]].to_numpy()
    assert ((values > 0) & (values < 1)).any(), "the data set must have fractional rows"
    files = ["--linguistic", str(linguistic), "--responses", str(responses)]
    _run("import_engine_data", "sim", *files, "--create")
    _run("evaluate_study", "sim", "--bootstrap", "40", "--out", str(tmp_path / "app"))
    subprocess.run(
        [
            sys.executable, "-m", "modeling.engine", "evaluate", *files,
            "--bootstrap", "40", "--out", str(tmp_path / "cli"),
        ],
        check=True, cwd=ROOT, capture_output=True,
    )  # fmt: skip
    cli = (tmp_path / "cli" / "evaluation.json").read_bytes()
    assert (tmp_path / "app" / "evaluation.json").read_bytes() == cli
    run = ModelRun.objects.get()
    assert run.source == "imported"
    assert run.evaluation_json.encode() == cli


@pytest.mark.django_db
def test_fractional_statuses_are_kept_and_are_not_gold(tmp_path):
    linguistic = tmp_path / "l.csv"
    linguistic.write_text("monologue,utterance,object,N,M,T\nm1,1,a,0,0.333,0.667\nm1,1,b,1,0,0\n")
    responses = tmp_path / "r.csv"
    responses.write_text(
        "participant,monologue,prefix,q1,q2,attention_passed\np1,m1,1,a,a;b,true\n"
    )
    files = ["--linguistic", str(linguistic), "--responses", str(responses)]
    output = _run("import_engine_data", "new", *files, "--create")
    assert "2 linguistic statuses, 1 imported participants" in output
    study = Study.objects.get(slug="new")
    table, _ = engine_tables(study=study, source="imported")
    assert table[["N", "M", "T"]].to_numpy().tolist() == [[0.0, 0.333, 0.667], [1.0, 0.0, 0.0]]
    # Gold cannot hold 0.333/0.667, so none is written and the run form starts on the table.
    assert not Adjudication.objects.exists()
    assert default_source(study=study) == "imported"


@pytest.mark.django_db
def test_a_one_hot_table_is_gold_as_well(engine_csvs):
    """A table of single statuses is the same data under gold and imported."""
    files = ["--linguistic", str(engine_csvs[0]), "--responses", str(engine_csvs[1])]
    _run("import_engine_data", "sim", *files, "--create")
    study = Study.objects.get(slug="sim")
    gold, _ = engine_tables(study=study, source="gold")
    imported, _ = engine_tables(study=study, source="imported")
    pd.testing.assert_frame_equal(gold, imported, check_dtype=False)


@pytest.mark.django_db
def test_importing_again_replaces_the_table_and_a_bad_file_changes_nothing(tmp_path, engine_csvs):
    files = ["--linguistic", str(engine_csvs[0]), "--responses", str(engine_csvs[1])]
    _run("import_engine_data", "sim", *files, "--create")
    before = list(ImportedStatus.objects.order_by("pk").values_list("n", "m", "t"))
    frame = pd.read_csv(engine_csvs[0])
    frame[["N", "M", "T"]] = np.tile([0.25, 0.25, 0.5], (len(frame), 1))
    frame.to_csv(tmp_path / "l.csv", index=False)
    responses = tmp_path / "r.csv"
    responses.write_text(
        "participant,monologue,prefix,q1,q2,attention_passed\nnew-1,m1,2,o1,,true\n"
        "new-2,m1,9,o1,,true\n"
    )
    again = ["--linguistic", str(tmp_path / "l.csv"), "--responses", str(responses)]
    with pytest.raises(CommandError, match=r"r.csv:3: prefix 9 out of range 1..4"):
        _run("import_engine_data", "sim", *again)
    assert list(ImportedStatus.objects.order_by("pk").values_list("n", "m", "t")) == before
    responses.write_text(
        "participant,monologue,prefix,q1,q2,attention_passed\nnew-1,m1,2,o1,,true\n"
    )
    _run("import_engine_data", "sim", *again)
    assert set(ImportedStatus.objects.values_list("n", "m", "t")) == {(0.25, 0.25, 0.5)}
    assert ImportedStatus.objects.count() == len(frame)
