"""The management commands: export, import (validated, atomic) and evaluate_study."""

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from django.core.management import CommandError, call_command

from modeling.models import ModelRun
from modeling.selectors import engine_tables
from studies.models import Study

ROOT = Path(__file__).resolve().parents[2]


def _run(*args) -> str:
    from io import StringIO

    out = StringIO()
    call_command(*args, stdout=out)
    return out.getvalue()


@pytest.mark.django_db
def test_selectors_give_the_engine_what_export_writes(imported_study, tmp_path):
    """The DataFrames of engine_tables, written by the engine's writer, are the exported files."""
    from modeling.engine.io import write_engine_csvs

    _run("export_engine_data", "sim", str(tmp_path / "export"))
    linguistic, responses = engine_tables(study=imported_study)
    write_engine_csvs(linguistic, responses, tmp_path / "direct")
    for name in ("linguistic.csv", "responses.csv"):
        assert (tmp_path / "export" / name).read_bytes() == (
            tmp_path / "direct" / name
        ).read_bytes()


@pytest.mark.django_db
def test_import_round_trips_the_data_set(imported_study, engine_csvs, tmp_path):
    """An imported data set exports as the same rows (statuses and answers)."""
    _run("export_engine_data", "sim", str(tmp_path))
    original_l = pd.read_csv(engine_csvs[0]).sort_values(["monologue", "utterance", "object"])
    exported_l = pd.read_csv(tmp_path / "linguistic.csv")
    pd.testing.assert_frame_equal(
        original_l.reset_index(drop=True), exported_l.reset_index(drop=True), check_dtype=False
    )
    original_r = pd.read_csv(engine_csvs[1], keep_default_na=False).set_index("participant")
    exported_r = pd.read_csv(tmp_path / "responses.csv", keep_default_na=False).set_index(
        "participant"
    )
    exported_r = exported_r.loc[original_r.index]
    assert (original_r["monologue"] == exported_r["monologue"]).all()
    assert (original_r["prefix"] == exported_r["prefix"]).all()
    assert (original_r["q1"] == exported_r["q1"]).all()
    assert (original_r["attention_passed"] == exported_r["attention_passed"]).all()
    same_q2 = [
        sorted(filter(None, a.split(";"))) == sorted(filter(None, b.split(";")))
        for a, b in zip(original_r["q2"], exported_r["q2"], strict=True)
    ]
    assert all(same_q2)


@pytest.mark.django_db
def test_evaluate_study_equals_the_engine_command_line(imported_study, engine_csvs, tmp_path):
    """evaluate_study --out writes the same evaluation.json as python -m modeling.engine."""
    output = _run(
        "evaluate_study", "sim", "--alpha", "0.5", "--fsm", "D", "--out", str(tmp_path / "app")
    )
    assert "csf_uniform" in output
    subprocess.run(
        [
            sys.executable, "-m", "modeling.engine", "evaluate",
            "--linguistic", str(engine_csvs[0]), "--responses", str(engine_csvs[1]),
            "--alpha", "0.5", "--fsm", "D", "--out", str(tmp_path / "cli"),
        ],
        check=True, cwd=ROOT, capture_output=True,
    )  # fmt: skip
    for name in ("evaluation.json", "predictions.csv", "table.csv", "comparisons.csv"):
        assert (tmp_path / "app" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), (
            name
        )
    run = ModelRun.objects.get()
    assert run.evaluation_json.encode() == (tmp_path / "cli" / "evaluation.json").read_bytes()


@pytest.mark.django_db
def test_evaluate_study_again_reuses_the_run(imported_study):
    """Re-running with the same data and parameters gives the same run, not a second one."""
    _run("evaluate_study", "sim", "--bootstrap", "50")
    _run("evaluate_study", "sim", "--bootstrap", "50")
    assert ModelRun.objects.count() == 1
    _run("evaluate_study", "sim", "--bootstrap", "50", "--seed", "1")
    assert ModelRun.objects.count() == 2


@pytest.mark.django_db
def test_evaluate_study_unknown_study():
    with pytest.raises(CommandError, match="No study with the slug 'nope'"):
        _run("evaluate_study", "nope")


@pytest.mark.django_db
def test_evaluate_study_without_data(demo_study):
    """A study with no annotations and no responses is refused with both reasons."""
    with pytest.raises(CommandError) as caught:
        _run("evaluate_study", demo_study.slug)
    assert "no linguistic statuses yet" in str(caught.value)
    assert "no survey responses yet" in str(caught.value)
    assert not ModelRun.objects.exists()


@pytest.mark.django_db
def test_create_makes_a_usable_study(imported_study):
    """--create names monologues, utterances and objects by the ids and draws a grid scene."""
    assert sorted(imported_study.monologues.values_list("slug", flat=True)) == [
        "m1",
        "m2",
        "m3",
        "m4",
    ]
    assert imported_study.scene_objects.count() == 8
    assert all(m.utterances.count() == 4 for m in imported_study.monologues.all())
    svg = imported_study.scene.image.read().decode()
    assert svg.startswith("<svg") and "o1" in svg and "o8" in svg
    assert "generated grid" in imported_study.description
    polygons = [o.polygon for o in imported_study.scene_objects.all()]
    assert len({str(p) for p in polygons}) == 8


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


@pytest.mark.django_db
def test_import_rejects_bad_files_line_by_line_and_writes_nothing(tmp_path):
    linguistic = _write(
        tmp_path / "l.csv",
        "monologue,utterance,object,N,M,T\nm1,1,a,1,0,0\nm1,1,b,0.5,0.4,0\n",
    )
    responses = _write(
        tmp_path / "r.csv",
        "participant,monologue,prefix,q1,q2,attention_passed\np1,m1,1,zz,,true\n",
    )
    with pytest.raises(CommandError) as caught:
        _run(
            "import_engine_data",
            "new",
            "--linguistic",
            str(linguistic),
            "--responses",
            str(responses),
            "--create",
        )
    message = str(caught.value)
    assert f"{linguistic}:3: N + M + T = 0.9, not 1" in message
    assert not Study.objects.filter(slug="new").exists()


@pytest.mark.django_db
def test_import_rejects_unknown_q1_object(tmp_path):
    linguistic = _write(tmp_path / "l.csv", "monologue,utterance,object,N,M,T\nm1,1,a,1,0,0\n")
    responses = _write(
        tmp_path / "r.csv",
        "participant,monologue,prefix,q1,q2,attention_passed\np1,m1,1,zz,,true\n",
    )
    with pytest.raises(CommandError, match=r"r.csv:2: q1 names unknown object 'zz'"):
        _run(
            "import_engine_data",
            "new",
            "--linguistic",
            str(linguistic),
            "--responses",
            str(responses),
            "--create",
        )
    assert not Study.objects.filter(slug="new").exists()


@pytest.mark.django_db
def test_import_into_existing_study_checks_ids(demo_study, tmp_path):
    """Ids must match the study's monologues (and utterance counts) and its objects."""
    linguistic = _write(
        tmp_path / "l.csv",
        "monologue,utterance,object,N,M,T\nm9,1,tube-1,1,0,0\nm9,1,ghost,1,0,0\n",
    )
    responses = _write(
        tmp_path / "r.csv",
        "participant,monologue,prefix,q1,q2,attention_passed\np1,m9,1,,,true\n",
    )
    with pytest.raises(CommandError) as caught:
        _run(
            "import_engine_data",
            demo_study.slug,
            "--linguistic",
            str(linguistic),
            "--responses",
            str(responses),
        )
    message = str(caught.value)
    assert f"{linguistic}:2: monologue 'm9' is not in study 'ofai-tube'" in message
    assert f"{linguistic}:3: object 'ghost' is not in study 'ofai-tube'" in message
    assert "the study's object(s) box, connection" in message


@pytest.mark.django_db
def test_import_refuses_create_over_existing_and_missing_study(demo_study, engine_csvs):
    args = ["--linguistic", str(engine_csvs[0]), "--responses", str(engine_csvs[1])]
    with pytest.raises(CommandError, match="already exists"):
        _run("import_engine_data", demo_study.slug, *args, "--create")
    with pytest.raises(CommandError, match="add --create"):
        _run("import_engine_data", "nothing-here", *args)


@pytest.mark.django_db
def test_import_twice_is_refused_atomically(imported_study, engine_csvs):
    """Importing the same participants again is refused and the study keeps its data."""
    from survey.models import Participant

    before = Participant.objects.filter(study=imported_study).count()
    with pytest.raises(CommandError, match="already in this study"):
        _run(
            "import_engine_data",
            "sim",
            "--linguistic",
            str(engine_csvs[0]),
            "--responses",
            str(engine_csvs[1]),
        )
    assert Participant.objects.filter(study=imported_study).count() == before


@pytest.mark.django_db
def test_import_missing_file(tmp_path):
    with pytest.raises(CommandError, match="no such file"):
        _run(
            "import_engine_data",
            "x",
            "--linguistic",
            str(tmp_path / "a.csv"),
            "--responses",
            str(tmp_path / "b.csv"),
            "--create",
        )


@pytest.mark.django_db
def test_import_holds_every_created_field_to_its_database_limit(tmp_path):
    """Ids and the study slug are checked against the models' fields before anything is written."""
    long_object, long_monologue = "o" * 51, "m" * 51
    linguistic = _write(
        tmp_path / "l.csv",
        "monologue,utterance,object,N,M,T\n"
        f"m1,1,a,1,0,0\nm1,1,{long_object},1,0,0\nm1,1,b\x00c,1,0,0\n"
        f"{long_monologue},1,a,1,0,0\n{long_monologue},1,{long_object},1,0,0\n"
        f"{long_monologue},1,b\x00c,1,0,0\n",
    )
    responses = _write(
        tmp_path / "r.csv", "participant,monologue,prefix,q1,q2,attention_passed\np1,m1,1,,,true\n"
    )
    args = ["--linguistic", str(linguistic), "--responses", str(responses), "--create"]
    with pytest.raises(CommandError) as caught:
        _run("import_engine_data", "new", *args)
    lines = str(caught.value).splitlines()
    assert (
        f"{linguistic}:3: object id {long_object!r} cannot name a new study's object: "
        "Ensure this value has at most 50 characters (it has 51)."
    ) in lines
    assert (
        f"{linguistic}:5: monologue id {long_monologue!r} cannot name a new study's monologue: "
        "Ensure this value has at most 50 characters (it has 51)."
    ) in lines
    assert any(
        line.startswith(f"{linguistic}:4: object id 'b\\x00c' cannot name") for line in lines
    )
    assert not Study.objects.exists()

    with pytest.raises(CommandError) as caught:
        _run("import_engine_data", "s" * 51, *args)
    assert str(caught.value) == (
        f"study slug {'s' * 51!r}: Ensure this value has at most 50 characters (it has 51)."
    )
    with pytest.raises(CommandError, match=r"'new\\n' is not a valid study slug"):
        _run("import_engine_data", "new\n", *args)
    assert not Study.objects.exists()


@pytest.mark.django_db
@pytest.mark.parametrize(
    ("participant", "problem"),
    [("p" * 101, "longer than 100 characters"), ("p\x00q", "NUL")],
    ids=["too-long", "nul"],
)
def test_import_holds_participant_ids_to_their_database_limit(tmp_path, participant, problem):
    """A participant id the participants' column cannot hold is reported with its line."""
    linguistic = _write(tmp_path / "l.csv", "monologue,utterance,object,N,M,T\nm1,1,a,1,0,0\n")
    responses = _write(
        tmp_path / "r.csv",
        "participant,monologue,prefix,q1,q2,attention_passed\n"
        f"p1,m1,1,,,true\n{participant},m1,1,a,a,true\n",
    )
    args = ["--linguistic", str(linguistic), "--responses", str(responses), "--create"]
    with pytest.raises(CommandError) as caught:
        _run("import_engine_data", "new", *args)
    assert f"{responses}:3:" in str(caught.value)
    assert problem in str(caught.value)
    assert not Study.objects.exists()
