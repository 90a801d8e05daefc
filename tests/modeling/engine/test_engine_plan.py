"""The planner: power by simulation, reproducible by seed, honest under no effect, and its CLI."""

import json
from dataclasses import replace
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest

from modeling.engine import simulate_study, write_engine_csvs
from modeling.engine.cli import main
from modeling.engine.evaluation import evaluate, predict_study
from modeling.engine.inputs import parse_inputs
from modeling.engine.plan import (
    LEAN_MODELS,
    SCHEMA,
    PlanDesign,
    PowerPlan,
    design_from_evaluation,
    design_from_inputs,
    design_from_simulator,
    designs_from_simulator,
    lean_predictions,
    plan_power,
)
from modeling.engine.study import study_arrays


def test_power_grows_with_participants_where_there_is_a_real_effect():
    # Noisy answers (70 % uniform) over 4 objects: the FSM beats always-F, by more as cells grow.
    design = design_from_simulator(noise=0.7, n_objects=4)
    plan = plan_power(design, grid=(1, 3, 9, 33), replicates=60, pair=("fsm", "always_f"))
    power = [p.power for p in plan.points]
    assert power[-1] >= 0.9 and power[0] <= 0.4
    # Monotone up to Monte Carlo error (the sizes share random numbers).
    assert all(b >= a - 0.1 for a, b in pairwise(power))
    assert all(p.a_better == p.rejections for p in plan.points[1:])
    assert plan.answer_participants_per_cell in (3, 9, 33)
    assert plan.answer.startswith(f"About {plan.answer_participants_per_cell} participants per")


def test_same_seed_same_plan_other_seed_other_draws():
    design = design_from_simulator(noise=0.5, n_objects=4)
    kwargs = {"grid": (2, 5), "replicates": 15, "pair": ("csf_uniform", "always_f")}
    first = plan_power(design, seed=7, **kwargs).to_dict()
    assert plan_power(design, seed=7, **kwargs).to_dict() == first
    assert plan_power(design, seed=8, **kwargs).to_dict() != first
    # Replicate r draws the same numbers whatever the grid: a point does not depend on the others.
    alone = plan_power(design, seed=7, **{**kwargs, "grid": (5,)}).to_dict()
    assert alone["points"][0] == first["points"][1]


def _one_third_familiar() -> PlanDesign:
    """Return a design whose truth is F for exactly a third of the predictions, always."""
    n_monologues, length, n_objects = 4, 3, 3
    probabilities = np.zeros((n_monologues, length, n_objects, 3))
    for o in range(n_objects):
        probabilities[:, :, o, o] = 1.0  # object 0 is I, object 1 A, object 2 F
    p_l = np.zeros_like(probabilities)
    p_l[..., 0] = 1.0
    return PlanDesign(
        monologues=("m1", "m2", "m3", "m4"),
        objects=("o1", "o2", "o3"),
        lengths=np.full(n_monologues, length),
        p_l=p_l,
        cell_probabilities=probabilities,
        exclusion_rate=0.0,
        source="test",
        crowd="filter",
    )


def test_power_is_at_most_about_alpha_without_an_effect():
    # Random is right with chance 1/3 independently of the truth and always-F is right on a
    # fixed third: each discordant pair is either way with chance 1/2, McNemar's null exactly.
    plan = plan_power(
        _one_third_familiar(), grid=(1, 4), replicates=200, pair=("random", "always_f"), seed=3
    )
    for point in plan.points:
        assert point.mean_accuracy_b == pytest.approx(1 / 3)
        assert point.power <= 0.05 + 0.04  # the exact test is conservative; MC error ~0.015
        assert point.ci95[0] <= 0.05
    assert plan.answer_participants_per_cell is None
    assert plan.answer.startswith(
        f"Not reached within 4 per cell: power {plan.points[-1].power:.2f} at 4, "
    )


def test_interval_is_clopper_pearson_and_contains_the_estimate():
    from statsmodels.stats.proportion import proportion_confint

    design = design_from_simulator(noise=0.7, n_objects=4)
    plan = plan_power(design, grid=(3,), replicates=40, pair=("fsm", "always_f"))
    (point,) = plan.points
    assert point.ci95[0] <= point.power <= point.ci95[1]
    if 0 < point.rejections < point.replicates:
        expected = proportion_confint(point.rejections, 40, alpha=0.05, method="beta")
        assert point.ci95 == pytest.approx(expected)


@pytest.mark.parametrize("seed, smoothing, fsm", [(0, 0.0, "W"), (1, 0.5, "D"), (2, 0.0, "D")])
def test_lean_predictions_equal_the_evaluations(seed, smoothing, fsm):
    study = simulate_study(seed=seed, n_participants=60 + 40 * seed, n_utterances=[3, 4, 2, 4])
    table, parsed = parse_inputs(study.linguistic, study.responses)
    arrays = study_arrays(table, parsed)
    predictions, _ = predict_study(arrays, seed=seed, alpha=smoothing, fsm=fsm, ml=False)
    truth, predicted = lean_predictions(
        arrays, LEAN_MODELS, seed=seed, smoothing=smoothing, fsm=fsm
    )
    np.testing.assert_array_equal(truth, predictions.truth)
    for model in LEAN_MODELS:
        np.testing.assert_array_equal(predicted[model], predictions.predicted[model], model)


def test_plan_round_trips_through_its_dict():
    design = design_from_simulator(n_objects=3)
    plan = plan_power(design, grid=(2,), replicates=5)
    data = json.loads(json.dumps(plan.to_dict()))
    assert data["schema"] == SCHEMA
    assert PowerPlan.from_dict(data) == plan
    assert list(plan.curve_frame()["participants_per_cell"]) == [2]


def test_bad_parameters_raise_one_line_each():
    design = design_from_simulator(n_objects=3)
    with pytest.raises(ValueError) as raised:
        plan_power(
            design, grid=(4, 2), replicates=0, pair=("fsm", "fsm"), significance=1.5, power=0
        )
    lines = str(raised.value).splitlines()
    assert len(lines) == 5
    assert lines[0].startswith("grid must be increasing")


def test_a_pilot_gives_the_same_design_from_its_csvs_and_from_its_evaluation():
    study = simulate_study(seed=2, n_participants=120, n_monologues=3, n_utterances=3)
    from_inputs = design_from_inputs(study.linguistic, study.responses)
    evaluation = evaluate(study.linguistic, study.responses, bootstrap=0)
    from_evaluation = design_from_evaluation(evaluation)
    np.testing.assert_allclose(from_evaluation.p_l, from_inputs.p_l)
    np.testing.assert_allclose(from_evaluation.cell_probabilities, from_inputs.cell_probabilities)
    assert from_evaluation.exclusion_rate == pytest.approx(from_inputs.exclusion_rate)
    # The filter crowd is csf_ml's fit either way (evaluation.json's table_ml and prior_ml).
    fitted = design_from_inputs(study.linguistic, study.responses, crowd="filter")
    fitted_too = design_from_evaluation(evaluation, crowd="filter")
    np.testing.assert_allclose(fitted.cell_probabilities, fitted_too.cell_probabilities, atol=1e-6)
    more = from_evaluation.repeated(2)
    assert len(more.monologues) == 6 and more.n_cells == 2 * from_evaluation.n_cells


def test_an_evaluation_with_an_unanswered_prefix_is_refused():
    study = simulate_study(seed=2, n_participants=120, n_monologues=2, n_utterances=3)
    evaluation = evaluate(study.linguistic, study.responses, bootstrap=0)
    evaluation = replace(
        evaluation, predictions=tuple(p for p in evaluation.predictions if p.utterance != 2)
    )
    with pytest.raises(ValueError, match="have no prediction"):
        design_from_evaluation(evaluation)


@pytest.fixture(scope="module")
def pilot(tmp_path_factory):
    folder = tmp_path_factory.mktemp("pilot")
    study = simulate_study(seed=0, n_participants=80, n_monologues=2, n_utterances=3, n_objects=3)
    linguistic, responses = write_engine_csvs(study.linguistic, study.responses, folder)
    evaluation = folder / "evaluation.json"
    evaluation.write_text(
        json.dumps(evaluate(study.linguistic, study.responses, bootstrap=0).to_dict())
    )
    return linguistic, responses, evaluation


@pytest.mark.parametrize("source", ["csvs", "evaluation", "simulator"])
def test_cli_plan_writes_plan_and_curve(tmp_path, pilot, source, capsys):
    linguistic, responses, evaluation = pilot
    given = {
        "csvs": ["--linguistic", linguistic, "--responses", responses],
        "evaluation": ["--from-evaluation", evaluation],
        "simulator": ["--objects", "3", "--monologues", "2"],
    }[source]
    args = [*given, "--grid", "2,4", "--replicates", "6", "--pair", "fsm:always_f"]
    assert main(["plan", *map(str, args), "--seed", "1", "--out", str(tmp_path)]) == 0
    assert {p.name for p in tmp_path.iterdir()} == {"plan.json", "power.csv"}
    plan = json.loads((tmp_path / "plan.json").read_text())
    assert plan["pair"] == ["fsm", "always_f"] and plan["seed"] == 1
    assert [p["participants_per_cell"] for p in plan["points"]] == [2, 4]
    assert plan["design"]["source"] == ("simulator" if source == "simulator" else "pilot")
    assert plan["answer"] in capsys.readouterr().out
    assert (tmp_path / "power.csv").read_text().startswith("participants_per_cell,")


def _bad_inputs(tmp_path: Path, pilot) -> dict:
    linguistic, responses, _ = pilot
    broken = tmp_path / "broken.json"
    broken.write_text('{"models":\n  [1,\n')
    not_evaluation = tmp_path / "other.json"
    not_evaluation.write_text("{}")
    bad_csv = tmp_path / "L.csv"
    bad_csv.write_text(linguistic.read_text().replace(",1,o1,", ",x,o1,", 1))
    return {
        "broken json": (["--from-evaluation", broken], f"{broken}:3: not valid JSON"),
        "not an evaluation": (["--from-evaluation", not_evaluation], f"{not_evaluation}: not an"),
        "missing file": (["--from-evaluation", tmp_path / "no.json"], "no.json: cannot read"),
        "bad csv": (["--linguistic", bad_csv, "--responses", responses], f"{bad_csv}:2:"),
        "one csv": (["--linguistic", linguistic], "--linguistic and --responses go together"),
        "both": (
            ["--linguistic", linguistic, "--responses", responses, "--from-evaluation", broken],
            "not both",
        ),
        "grid": (["--grid", "8,4"], "error: grid must be increasing"),
        "pair": (["--pair", "fsm:csf_nope"], "error: pair must be two different models"),
        "power": (["--power", "1.5"], "error: power must be a number strictly between 0 and 1"),
        "replicates": (["--replicates", "0"], "error: replicates must be a whole number"),
    }


@pytest.mark.parametrize(
    "case",
    [
        "broken json",
        "not an evaluation",
        "missing file",
        "bad csv",
        "one csv",
        "both",
        "grid",
        "pair",
        "power",
        "replicates",
    ],
)
def test_cli_plan_bad_input_exits_2_and_writes_nothing(tmp_path, pilot, case, capsys):
    args, message = _bad_inputs(tmp_path, pilot)[case]
    out = tmp_path / "out"
    assert main(["plan", *map(str, args), "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_csf_ml_is_planned_through_the_evaluations_own_refits():
    design = design_from_simulator(n_monologues=2, n_utterances=3, n_objects=3)
    plan = plan_power(design, grid=(3,), replicates=2, pair=("csf_ml", "fsm"))
    (point,) = plan.points
    assert plan.pair == ("csf_ml", "fsm") and point.replicates == 2
    assert 0 <= point.mean_accuracy_a <= 1


# Item: the design seed and the crowd seed apart, and plans averaged over several designs.


def test_the_crowd_seed_redraws_the_crowds_not_the_design(tmp_path):
    args = ["plan", "--grid", "2", "--replicates", "6", "--objects", "3", "--monologues", "2"]
    plans = {}
    for name, extra in {
        "default": [],
        "seed 5": ["--seed", "5"],
        "design seed 5": ["--design-seed", "5"],
    }.items():
        out = tmp_path / name.replace(" ", "-")
        assert main([*args, *extra, "--out", str(out)]) == 0
        plans[name] = json.loads((out / "plan.json").read_text())
    default, crowd, design = plans["default"], plans["seed 5"], plans["design seed 5"]
    # --seed draws other crowds for the same design; --design-seed another design.
    assert crowd["design"] == default["design"] and crowd["design"]["design_seed"] == 0
    assert crowd["seed"] == 5 and default["seed"] == 0
    assert design["seed"] == 0 and design["design"]["design_seed"] == 5
    assert design["design_seeds"] == [5] and default["design_seeds"] == [0]
    five = design_from_simulator(n_objects=3, n_monologues=2, seed=5)
    zero = design_from_simulator(n_objects=3, n_monologues=2, seed=0)
    assert five.design_seed == 5 and not np.array_equal(five.p_l, zero.p_l)
    # The plan of design seed 5 is plan_power's on design 5 with crowd seed 0.
    expected = plan_power(five, grid=(2,), replicates=6).to_dict()
    assert design["points"] == json.loads(json.dumps(expected["points"]))


def test_a_plan_of_several_designs_averages_their_powers():
    from statsmodels.stats.proportion import proportion_confint

    designs = designs_from_simulator(designs=4, design_seed=2, noise=0.7, n_objects=4)
    assert [d.design_seed for d in designs] == [2, 3, 4, 5]
    kwargs = {"grid": (2, 4), "replicates": 20, "pair": ("fsm", "always_f"), "seed": 3}
    plan = plan_power(designs, **kwargs)
    assert plan.designs == 4 and plan.design_seeds == (2, 3, 4, 5) and plan.replicates == 20
    assert plan.variation == "crowd and design"
    assert "mean over 4 simulated designs (design seeds 2-5)" in plan.interval
    for point in plan.points:
        powers = np.array(point.design_powers)
        assert len(powers) == 4 and point.replicates == 80
        assert point.power == pytest.approx(powers.mean())
        assert point.rejections == round(powers.sum() * 20)
        # The hull of Student's t over the designs' powers and Clopper-Pearson over all 80.
        half = 3.182446305284263 * powers.std(ddof=1) / 2  # t(0.975, 3), √4
        low, high = proportion_confint(point.rejections, 80, alpha=0.05, method="beta")
        assert point.ci95[0] == pytest.approx(max(0.0, min(powers.mean() - half, low)))
        assert point.ci95[1] == pytest.approx(min(1.0, max(powers.mean() + half, high)))
    # Design 0 draws the crowds a plan of it alone draws: adding designs changes no earlier one.
    alone = plan_power(designs[0], **kwargs)
    assert [p.design_powers[0] for p in plan.points] == [p.power for p in alone.points]
    assert alone.variation == "crowd" and "design seed 2" in alone.interval
    assert "crowds' variation only" in alone.interval
    # Other designs give other powers somewhere: the average is over more than one curve.
    assert any(len(set(p.design_powers)) > 1 for p in plan.points)


def test_a_plan_answer_names_its_interval():
    designs = designs_from_simulator(designs=2, noise=0.7, n_objects=4)
    kwargs = {"grid": (9, 33), "replicates": 20, "pair": ("fsm", "always_f")}
    several = plan_power(designs, **kwargs)
    one = plan_power(designs[0], **kwargs)
    assert "95% interval over 2 designs" in several.answer
    assert "95% MC interval" in one.answer


def test_a_pilot_plan_says_its_interval_covers_the_crowds_only():
    plan = plan_power(_one_third_familiar(), grid=(1,), replicates=3, pair=("random", "always_f"))
    assert plan.design_seeds == () and plan.design["design_seed"] is None
    assert plan.interval == (
        "The 95% intervals cover the simulated crowds' variation only: every replicate answers "
        "the pilot's own design."
    )


def test_a_plan_of_several_designs_round_trips_and_an_older_plan_reads_as_one_design():
    designs = designs_from_simulator(designs=2, n_objects=3)
    plan = plan_power(designs, grid=(2,), replicates=3)
    data = json.loads(json.dumps(plan.to_dict()))
    assert data["variation"] == "crowd and design" and data["designs"] == 2
    assert PowerPlan.from_dict(data) == plan
    # A plan.json written before designs had none of the new keys.
    single = plan_power(designs[0], grid=(2,), replicates=3).to_dict()
    older = {k: v for k, v in single.items() if k not in ("designs", "design_seeds", "variation")}
    older = {**older, "interval": None, "design": {**single["design"]}}
    older["design"].pop("design_seed")
    older["points"] = [
        {k: v for k, v in p.items() if k != "design_powers"} for p in older["points"]
    ]
    read = PowerPlan.from_dict(older)
    assert read.designs == 1 and read.variation == "crowd" and read.design_seeds == ()
    assert read.points[0].design_powers == (read.points[0].power,)
    assert "crowds' variation only" in read.interval


@pytest.mark.parametrize(
    "designs, message",
    [(0, "designs must be a whole number from 1 to 1000, not 0"), (True, "not True")],
)
def test_a_bad_number_of_designs_is_refused(designs, message):
    design = design_from_simulator(n_objects=3)
    with pytest.raises(ValueError, match=message):
        designs_from_simulator(designs=designs, n_objects=3)
    with pytest.raises(ValueError, match="designs must be a whole number from 1 to 1000, not 0"):
        plan_power([], grid=(2,), replicates=2)
    assert design.design_seed == 0


def test_designs_of_different_shapes_are_refused():
    designs = [design_from_simulator(n_objects=3), design_from_simulator(n_objects=4)]
    with pytest.raises(ValueError, match="every design must have the same monologues"):
        plan_power(designs, grid=(2,), replicates=2)


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--designs", "2"], "--design-seed and --designs vary the simulator's design"),
        (["--design-seed", "3"], "a pilot's design is its own"),
    ],
)
def test_cli_plan_refuses_design_options_with_a_pilot(tmp_path, pilot, extra, message, capsys):
    out = tmp_path / "out"
    args = ["plan", "--from-evaluation", str(pilot[2]), *extra, "--out", str(out)]
    assert main(args) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_cli_plan_refuses_no_designs(tmp_path, capsys):
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as raised:
        main(["plan", "--designs", "0", "--out", str(out)])
    assert raised.value.code == 2 and "--designs" in capsys.readouterr().err
    assert not out.exists()


def test_cli_plan_of_several_designs_prints_what_its_interval_covers(tmp_path, capsys):
    out = tmp_path / "out"
    args = ["plan", "--designs", "3", "--design-seed", "1", "--grid", "2", "--replicates", "4"]
    assert main([*args, "--objects", "3", "--monologues", "2", "--out", str(out)]) == 0
    plan = json.loads((out / "plan.json").read_text())
    assert plan["designs"] == 3 and plan["design_seeds"] == [1, 2, 3]
    assert plan["points"][0]["replicates"] == 12
    printed = capsys.readouterr().out.splitlines()
    assert printed[-2] == plan["answer"] and printed[-1] == plan["interval"]
    assert "cover the variation between designs as well as between crowds" in printed[-1]
