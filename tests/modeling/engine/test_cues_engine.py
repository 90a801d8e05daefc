"""Protocol 3 steps 22-23: cues.csv, the multimodal models, and the naive yardstick."""

import json

import numpy as np
import pandas as pd
import pytest

from modeling.engine import evaluate, simulate_study
from modeling.engine.cli import main
from modeling.engine.cues import CueInterval, cue_distributions
from modeling.engine.inputs import InputError
from modeling.engine.io import cues_csv, read_cues
from modeling.engine.multimodal import MULTIMODAL_MODELS, fsm_mm_table, joint_observations
from modeling.engine.results import EvaluationResult

from .naive_cues import (
    cues_naive,
    evaluate_mm_naive,
    fit_ml_mm_naive,
    fsm_mm_naive,
    ml_mm_log_likelihood_naive,
    ml_mm_sequences,
)
from .test_engine_naive_equivalence import random_study


def random_cues(linguistic: pd.DataFrame, seed: int):
    """Return random intervals (with overlaps, spills and idle annotators) and their cues.csv."""
    rng = np.random.default_rng([seed, 22])
    objects = sorted(set(linguistic["object"]))
    lengths = linguistic.groupby("monologue")["utterance"].max()
    intervals, frames = {}, []
    for monologue, length in lengths.items():
        bounds = np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 3.0, size=length))])
        steps = list(zip(bounds[:-1].tolist(), bounds[1:].tolist(), strict=True))
        annotators = [f"c{k}" for k in range(int(rng.integers(0, 4)))]
        marked = []
        for annotator in annotators[: max(0, len(annotators) - 1)] or annotators:
            for _ in range(int(rng.integers(0, 8))):
                start = float(rng.uniform(0, bounds[-1]))
                end = start + float(rng.choice([0.2, 1.0, 3.0]))
                kind = ("gaze", "gesture")[int(rng.integers(2))]
                marked.append(
                    (annotator, objects[int(rng.integers(len(objects)))], kind, start, end)
                )
        # An interval ending exactly where a step begins does not overlap it.
        if annotators and length > 1:
            marked.append((annotators[0], objects[0], "gesture", bounds[0], bounds[1]))
        intervals[monologue] = (marked, annotators, steps)
        engine = cue_distributions(
            [CueInterval(*i) for i in marked], annotators=annotators, objects=objects, steps=steps
        )
        frames += [(monologue, t, o, *p) for (t, o), p in engine.items()]
    cues = pd.DataFrame(
        frames, columns=["monologue", "utterance", "object", "none", "gaze", "gesture"]
    )
    return intervals, cues


@pytest.mark.parametrize("seed", range(20))
def test_step_22_engine_equals_naive_loops(seed):
    linguistic, _ = random_study(seed)
    intervals, cues = random_cues(linguistic, seed)
    objects = sorted(set(linguistic["object"]))
    for monologue, (marked, annotators, steps) in intervals.items():
        naive = cues_naive(marked, annotators=annotators, objects=objects, steps=steps)
        rows = cues[cues["monologue"] == monologue]
        for row in rows.itertuples(index=False):
            expected = naive[(row.utterance, row.object)]
            assert [row.none, row.gaze, row.gesture] == pytest.approx(expected, abs=1e-12)


def test_step_22_gesture_wins_and_touching_is_not_overlapping():
    marked = [("k", "cup", "gaze", 0.0, 2.0), ("k", "cup", "gesture", 1.5, 2.0)]
    steps = [(0.0, 1.0), (1.0, 2.0), (2.0, 3.0)]
    naive = cues_naive(marked, annotators=["k", "j"], objects=["cup"], steps=steps)
    assert naive[(1, "cup")] == [0.5, 0.5, 0.0]
    assert naive[(2, "cup")] == [0.5, 0.0, 0.5]  # gesture wins over gaze for k
    assert naive[(3, "cup")] == [1.0, 0.0, 0.0]  # [0, 2) ends where step 3 begins


@pytest.mark.parametrize("seed", range(30))
@pytest.mark.parametrize("alpha", [0.0, 0.5])
def test_step_23_engine_equals_naive_on_random_studies(seed, alpha):
    linguistic, responses = random_study(seed)
    _, cues = random_cues(linguistic, seed)
    fast = evaluate(linguistic, responses, cues=cues, alpha=alpha, bootstrap=0, ml=False)
    fast = fast.to_dict()
    naive = evaluate_mm_naive(linguistic, responses, cues, alpha=alpha)
    np.testing.assert_allclose(
        np.reshape(fast["counts_mm"], (3, 9, 3)), naive["counts_mm"], rtol=1e-12, atol=1e-12
    )
    np.testing.assert_allclose(
        np.reshape(fast["table_mm"], (3, 9, 3)), naive["table_mm"], rtol=1e-12, atol=1e-12
    )
    assert len(fast["predictions"]) == len(naive["predictions"])
    for f, n in zip(fast["predictions"], naive["predictions"], strict=True):
        assert (f["monologue"], f["object"], f["utterance"]) == (
            n["monologue"],
            n["object"],
            n["utterance"],
        )
        assert f["cues"] == pytest.approx(n["cues"], abs=1e-12)
        for model, belief in n["beliefs"].items():
            assert f["beliefs"][model] == pytest.approx(belief, abs=1e-12), (model, f, n)


def test_fsm_mm_table_is_step_23s_rule():
    np.testing.assert_array_equal(fsm_mm_table(), fsm_mm_naive())


@pytest.mark.parametrize("seed", [0, 3, 5])
def test_csf_mm_ml_log_likelihood_equals_naive_and_no_naive_fit_beats_it(seed):
    linguistic, responses = random_study(seed)
    _, cues = random_cues(linguistic, seed)
    fast = evaluate(linguistic, responses, cues=cues, bootstrap=0)
    sequences = [s for s in ml_mm_sequences(linguistic, responses, cues).values() if s]
    table = fast.table_mm_ml.tolist()
    engine_ll = fast.log_likelihood["csf_mm_ml"]
    naive_ll = ml_mm_log_likelihood_naive(table, fast.prior_mm_ml.tolist(), sequences)
    assert naive_ll == pytest.approx(engine_ll, rel=1e-12, abs=1e-12)
    for name, prior in (("csf_mm_uniform", [1 / 3] * 3), ("csf_mm_informed", [0.05, 0.1, 0.85])):
        value = ml_mm_log_likelihood_naive(fast.table_mm.tolist(), prior, sequences)
        expected = fast.log_likelihood[name]
        assert (value == -np.inf and expected is None) or value == pytest.approx(
            expected, rel=1e-12
        )
    _, _, best = fit_ml_mm_naive(sequences)
    # Step 17's rule: two implementations agree within 1e-6 relative; the engine is not worse.
    assert engine_ll >= best - 1e-6 * max(1.0, abs(best))


def test_cues_that_say_nothing_give_the_linguistic_models_beliefs():
    study = simulate_study(seed=4)
    cues = study.linguistic[["monologue", "utterance", "object"]].assign(
        none=1.0, gaze=0.0, gesture=0.0
    )
    result = evaluate(study.linguistic, study.responses, cues=cues, bootstrap=0)
    for with_cues, without in (
        ("csf_mm_uniform", "csf_uniform"),
        ("csf_mm_informed", "csf_informed"),
    ):
        for row in result.predictions:
            assert row.beliefs[with_cues] == pytest.approx(row.beliefs[without], abs=1e-12)
    # The same likelihood over the same data: csf_mm_ml's fit is csf_ml's.
    assert result.log_likelihood["csf_mm_ml"] == pytest.approx(
        result.log_likelihood["csf_ml"], rel=1e-6
    )


def test_joint_observations_are_l_major_products():
    p_l = np.array([0.2, 0.3, 0.5])
    p_c = np.array([0.6, 0.3, 0.1])
    joint = joint_observations(p_l, p_c)
    assert joint.tolist() == pytest.approx([a * b for a in p_l for b in p_c])
    with pytest.raises(ValueError, match="must both be"):
        joint_observations(p_l, p_c[:2])


# --------------------------------------------------------------------------------------------
# Results, outputs and byte-identity without cues


def _simulated(tmp_path, **options):
    study = simulate_study(seed=2, cues=True, cue_strength=0.8, **options)
    lin = tmp_path / "linguistic.csv"
    lin.write_text(study.linguistic.to_csv(index=False))
    resp = tmp_path / "responses.csv"
    resp.write_text(study.responses.to_csv(index=False))
    cues = tmp_path / "cues.csv"
    cues.write_text(cues_csv(study.cues))
    return study, lin, resp, cues


def test_evaluate_with_cues_adds_the_multimodal_models_after_the_others(tmp_path):
    study, *_ = _simulated(tmp_path)
    without = evaluate(study.linguistic, study.responses, bootstrap=20)
    result = evaluate(study.linguistic, study.responses, cues=study.cues, bootstrap=20)
    assert result.models == (*without.models, *MULTIMODAL_MODELS)
    assert result.options.protocol == 3 and without.options.protocol == 2
    data = result.to_dict()
    keys = list(data)
    assert keys.index("table_mm") == keys.index("counts") + 1
    assert keys.index("table_mm_ml") == keys.index("prior_ml") + 1
    assert np.asarray(data["table_mm"]).shape == (27, 3)
    assert np.asarray(data["table_mm_ml"]).shape == (27, 3)
    assert set(data["log_likelihood"]) >= {"csf_mm_uniform", "csf_mm_informed", "csf_mm_ml"}
    # Holm over all pairs, the new models' included (step 12's order).
    assert len(result.comparisons) == len(result.models) * (len(result.models) - 1) // 2
    assert EvaluationResult.from_dict(data).to_dict() == data
    plain = without.to_dict()
    assert not {"table_mm", "counts_mm", "table_mm_ml", "prior_mm_ml"} & set(plain)
    assert all("cues" not in p for p in plain["predictions"])
    # The linguistic models' numbers do not change with cues.
    for model in without.models:
        assert result.accuracy[model] == without.accuracy[model]
    assert "Does adding cues help?" in result.summary().as_markdown()
    assert "Does adding cues help?" not in without.summary().as_markdown()


def test_cli_evaluate_with_cues_writes_table_mm_and_the_report_section(tmp_path, capsys):
    _, lin, resp, cues = _simulated(tmp_path)
    out = tmp_path / "out"
    status = main(
        ["evaluate", "--linguistic", str(lin), "--responses", str(resp), "--cues", str(cues),
         "--out", str(out), "--bootstrap", "10"]
    )  # fmt: skip
    assert status == 0
    assert "csf_mm_ml" in capsys.readouterr().out
    evaluation = json.loads((out / "evaluation.json").read_text())
    assert evaluation["options"]["protocol"] == 3
    table = pd.read_csv(out / "table_mm.csv")
    assert len(table) == 27
    assert list(table.columns[:3]) == ["previous", "linguistic", "cue"]
    assert table.loc[1, ["previous", "linguistic", "cue"]].tolist() == ["I", "N", "gaze"]
    predictions = pd.read_csv(out / "predictions.csv")
    assert {"p_none", "p_gaze", "p_gesture", "csf_mm_ml", "fsm_mm_F"} <= set(predictions.columns)
    report = (out / "report.md").read_text()
    assert "## Does adding cues help?" in report
    assert "(F, N, gesture)" in report

    plain = tmp_path / "plain"
    assert main(["evaluate", "--linguistic", str(lin), "--responses", str(resp), "--out", str(plain), "--bootstrap", "10"]) == 0  # fmt: skip
    assert not (plain / "table_mm.csv").exists()
    assert "p_none" not in pd.read_csv(plain / "predictions.csv").columns


def test_cues_csv_round_trips(tmp_path):
    study = simulate_study(seed=3, cues=True)
    path = tmp_path / "cues.csv"
    path.write_text(cues_csv(study.cues), encoding="utf-8")
    back = read_cues(path)
    assert cues_csv(back.reset_index(drop=True)) == cues_csv(study.cues)
    assert path.read_text().splitlines()[0] == "monologue,utterance,object,none,gaze,gesture"


# --------------------------------------------------------------------------------------------
# cues.csv's validation: every rule sends its bad input and checks its message


def _tiny():
    linguistic = pd.DataFrame(
        [("m1", 1, "a", 1, 0, 0), ("m1", 1, "b", 0, 1, 0), ("m1", 2, "a", 0, 0, 1),
         ("m1", 2, "b", 1, 0, 0), ("m2", 1, "a", 1, 0, 0), ("m2", 1, "b", 0, 0, 1)],
        columns=["monologue", "utterance", "object", "N", "M", "T"],
    )  # fmt: skip
    responses = pd.DataFrame(
        [("p1", "m1", 1, "a", "a;b", True), ("p2", "m1", 2, "b", "", True),
         ("p3", "m2", 1, "", "a", True)],
        columns=["participant", "monologue", "prefix", "q1", "q2", "attention_passed"],
    )  # fmt: skip
    cues = linguistic[["monologue", "utterance", "object"]].assign(none=1.0, gaze=0.0, gesture=0.0)
    return linguistic, responses, cues.astype(object)


def _problems(cues: pd.DataFrame) -> list[str]:
    linguistic, responses, _ = _tiny()
    with pytest.raises(InputError) as error:
        evaluate(linguistic, responses, cues=cues, bootstrap=0, ml=False)
    return error.value.problems


def test_valid_tiny_cues_evaluate():
    linguistic, responses, cues = _tiny()
    result = evaluate(linguistic, responses, cues=cues, bootstrap=0, ml=False)
    assert result.models[-3:] == ("csf_mm_uniform", "csf_mm_informed", "fsm_mm")


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda c: c.drop(columns="gaze"), "cues.csv:1: missing column 'gaze'"),
        (lambda c: c.iloc[:0], "cues.csv:2: no data rows"),
        (lambda c: c.assign(gaze=["x", 0, 0, 0, 0, 0]), "cues.csv:2: gaze 'x' is not a number"),
        (
            lambda c: c.assign(none=[1.5, 1, 1, 1, 1, 1], gesture=[-0.5, 0, 0, 0, 0, 0]),
            "cues.csv:2: gesture '-0.5' is negative",
        ),
        (
            lambda c: c.assign(none=[0.5, 1, 1, 1, 1, 1]),
            "cues.csv:2: none + gaze + gesture = 0.5, not 1 (within 1e-06)",
        ),
        (
            lambda c: c.assign(utterance=["x", 1, 2, 2, 1, 1]),
            "cues.csv:2: utterance 'x' is not a positive integer",
        ),
        (
            lambda c: c.assign(monologue=["", "m1", "m1", "m1", "m2", "m2"]),
            "cues.csv:2: empty monologue",
        ),
        (lambda c: c.assign(object=["a", "", "a", "b", "a", "b"]), "cues.csv:3: empty object"),
        (
            lambda c: pd.concat([c, c.iloc[[0]]], ignore_index=True),
            "cues.csv:8: duplicate row for monologue 'm1' utterance 1 object 'a' (first on line 2)",
        ),
        (lambda c: c.drop(index=3), "utterance 2 has no row for object(s) 'b'"),
        (
            lambda c: c.assign(monologue=["m1", "m1", "m1", "m1", "m3", "m3"]),
            "cues.csv:6: unknown monologue 'm3'",
        ),
        (
            lambda c: c.assign(monologue=["m1", "m1", "m1", "m1", "m3", "m3"]),
            "cues.csv:2: no rows for monologue 'm2' (the table must list every monologue of the "
            "linguistic table)",
        ),
        (
            lambda c: c.assign(object=["a", "z", "a", "z", "a", "z"]),
            "cues.csv:2: unknown object(s) 'z'",
        ),
        (
            lambda c: c.assign(object=["a", "z", "a", "z", "a", "z"]),
            "cues.csv:2: no rows for object(s) 'b'",
        ),
        (
            lambda c: pd.concat([c, c.iloc[4:6].assign(utterance=2)], ignore_index=True),
            "cues.csv:6: monologue 'm2' has 2 step(s) here and 1 in the linguistic table",
        ),
    ],
)
def test_every_cues_rule_names_file_line_and_fault(change, message):
    _, _, cues = _tiny()
    problems = _problems(change(cues))
    assert any(message in p for p in problems), problems


def test_cli_refuses_a_bad_cues_csv_with_exit_2_and_writes_nothing(tmp_path, capsys):
    linguistic, responses, cues = _tiny()
    lin, resp, bad = tmp_path / "l.csv", tmp_path / "r.csv", tmp_path / "cues.csv"
    linguistic.to_csv(lin, index=False)
    responses.to_csv(resp, index=False)
    cues.assign(gaze=["x", 0, 0, 0, 0, 0]).to_csv(bad, index=False)
    out = tmp_path / "out"
    status = main(
        ["evaluate", "--linguistic", str(lin), "--responses", str(resp), "--cues", str(bad),
         "--out", str(out)]
    )  # fmt: skip
    assert status == 2
    assert f"{bad}:2: gaze 'x' is not a number" in capsys.readouterr().err
    assert not out.exists()
    missing = main(
        ["evaluate", "--linguistic", str(lin), "--responses", str(resp), "--cues",
         str(tmp_path / "nope.csv"), "--out", str(out)]
    )  # fmt: skip
    assert missing == 2
    assert "nope.csv:1: no such file" in capsys.readouterr().err
    assert not out.exists()


# --------------------------------------------------------------------------------------------
# The simulator


def test_a_crowd_that_ignores_cues_answers_as_without_them():
    plain = simulate_study(seed=7)
    ignoring = simulate_study(seed=7, cues=True, cue_strength=0.0)
    pd.testing.assert_frame_equal(plain.responses, ignoring.responses)
    pd.testing.assert_frame_equal(plain.linguistic, ignoring.linguistic)
    assert plain.cues is None and ignoring.cues is not None
    reacting = simulate_study(seed=7, cues=True, cue_strength=1.0)
    assert not plain.responses.equals(reacting.responses)


def test_simulated_cues_come_from_their_intervals_by_step_22():
    study = simulate_study(seed=5, cues=True, n_cue_annotators=3)
    assert set(study.cue_intervals["annotator"]) <= {"c1", "c2", "c3"}
    assert study.cues[["gaze", "gesture"]].to_numpy().sum() > 0
    sums = study.cues[["none", "gaze", "gesture"]].sum(axis=1)
    assert np.allclose(sums, 1)
    assert np.isin(study.cues[["none", "gaze", "gesture"]].to_numpy() * 3, [0, 1, 2, 3]).all()


def test_cue_strength_outside_0_to_1_is_refused():
    with pytest.raises(ValueError, match="cue strength must be in"):
        simulate_study(seed=1, cues=True, cue_strength=1.5)


def test_cli_simulate_writes_cues_csv(tmp_path, capsys):
    out = tmp_path / "sim"
    assert main(["simulate", "--out", str(out), "--cues", "--cue-strength", "0.5"]) == 0
    assert (out / "cues.csv").exists()
    assert main(["simulate", "--out", str(tmp_path / "plain")]) == 0
    assert not (tmp_path / "plain" / "cues.csv").exists()
    with pytest.raises(SystemExit):
        main(["simulate", "--out", str(out), "--cues", "--cue-strength", "2"])
    assert "--cue-strength" in capsys.readouterr().err


# --------------------------------------------------------------------------------------------
# The planner


def test_plan_csf_mm_ml_vs_csf_ml_with_a_crowd_reacting_to_cues():
    from modeling.engine.plan import design_from_simulator, plan_power

    design = design_from_simulator(cues=True, cue_strength=1.0)
    assert design.p_c is not None and design.summary()["cues"] is True
    plan = plan_power(design, grid=(6,), replicates=2, pair=("csf_mm_ml", "csf_ml"))
    assert plan.pair == ("csf_mm_ml", "csf_ml")
    assert "csf_mm_ml vs csf_ml" in plan.answer
    assert plan.points[-1].mean_accuracy_a > plan.points[-1].mean_accuracy_b
    plain = design_from_simulator()
    assert "cues" not in plain.summary()
    with pytest.raises(ValueError, match="the multimodal models need a design with cues"):
        plan_power(plain, grid=(2,), replicates=1, pair=("csf_mm_ml", "csf_ml"))


def test_cli_plans_csf_mm_ml_vs_csf_ml_and_refuses_it_without_cues(tmp_path, capsys):
    out = tmp_path / "plan"
    args = ["plan", "--out", str(out), "--grid", "2", "--replicates", "1"]
    assert main([*args, "--pair", "csf_mm_ml:csf_ml", "--cues", "--cue-strength", "1"]) == 0
    plan = json.loads((out / "plan.json").read_text())
    assert plan["pair"] == ["csf_mm_ml", "csf_ml"]
    assert "csf_mm_ml vs csf_ml" in plan["answer"]
    capsys.readouterr()
    empty = tmp_path / "refused"
    assert main(["plan", "--out", str(empty), "--grid", "2", "--replicates", "2",
                 "--pair", "csf_mm_ml:csf_ml"]) == 2  # fmt: skip
    assert "the multimodal models need cues (--cues)" in capsys.readouterr().err
    assert not empty.exists()


# --------------------------------------------------------------------------------------------
# The robot


def _robot_model():
    from modeling.engine import CognitiveStatusFilter
    from modeling.engine.robot import with_cues

    study = simulate_study(seed=6, cues=True, cue_strength=1.0, n_participants=600)
    result = evaluate(study.linguistic, study.responses, cues=study.cues, bootstrap=0, ml=False)
    plain = CognitiveStatusFilter.from_table(result.table, counts=result.counts).to_dict()
    return plain, with_cues(plain, result.to_dict()["table_mm"]), result


def test_robot_observes_cues_with_the_multimodal_table():
    from modeling.engine.robot import CognitiveStatusEngine, observe

    _, model, result = _robot_model()
    assert json.loads(json.dumps(model))["table_mm"] == result.to_dict()["table_mm"]
    engine = CognitiveStatusEngine.from_dict(model, objects=["o1", "o2"])
    after = engine.observe({"o1": "M"}, cues={"o2": "gesture"})
    # By hand: o2 is not mentioned, with a gesture, from the prior: symbol (N, gesture) = 2.
    prior = np.asarray(model["prior"])
    expected = prior @ result.table_mm[:, 2, :]
    assert after["o2"] == pytest.approx((expected / expected.sum()).tolist(), abs=1e-12)
    mentioned = prior @ result.table_mm[:, 3, :]  # (M, none)
    assert after["o1"] == pytest.approx((mentioned / mentioned.sum()).tolist(), abs=1e-12)
    # A soft cue, and the stateless observe, agree with the engine.
    soft = observe(model, {"o1": [0.2, 0.3, 0.5]}, {"o1": "T"}, {"o1": {"gaze": 0.5, "none": 0.5}})
    p_lc = joint_observations(np.array([0, 0, 1.0]), np.array([0.5, 0.5, 0]))
    raw = np.einsum("i,l,ils->s", [0.2, 0.3, 0.5], p_lc, result.table_mm)
    assert soft["o1"] == pytest.approx((raw / raw.sum()).tolist(), abs=1e-12)
    # Without cues the multimodal table's (l, none) rows are used.
    again = CognitiveStatusEngine.from_dict(model, objects=["o1"]).observe({"o1": "T"})
    top = prior @ result.table_mm[:, 6, :]
    assert again["o1"] == pytest.approx((top / top.sum()).tolist(), abs=1e-12)


def test_robot_model_with_cues_still_loads_as_a_filter_and_bad_cues_are_refused():
    from modeling.engine import CognitiveStatusFilter
    from modeling.engine.robot import CognitiveStatusEngine, observe, with_cues

    plain, model, _ = _robot_model()
    np.testing.assert_array_equal(
        CognitiveStatusFilter.from_dict(model).table_, CognitiveStatusFilter.from_dict(plain).table_
    )
    with pytest.raises(ValueError, match="fitted without cues"):
        observe(plain, None, {"o1": "M"}, {"o1": "gaze"})
    engine = CognitiveStatusEngine.from_dict(model, objects=["o1"])
    before = engine.beliefs
    with pytest.raises(ValueError, match="cue must be one of"):
        engine.observe({"o1": "M"}, {"o1": "wink"})
    with pytest.raises(ValueError, match=r"unknown cue\(s\) \['wink'\]"):
        engine.observe({}, {"o1": {"wink": 1.0}})
    with pytest.raises(ValueError, match="cue must sum to 1"):
        engine.observe({}, {"o1": [0.5, 0.1, 0.1]})
    assert engine.beliefs == before  # bad input changes nothing
    with pytest.raises(ValueError, match="27 rows of 3"):
        with_cues(plain, [[1, 0, 0]] * 9)
    with pytest.raises(ValueError, match="must sum to 1"):
        with_cues(plain, [[0.5, 0, 0]] * 27)
    with pytest.raises(ValueError, match="cue_statuses must be"):
        CognitiveStatusEngine.from_dict({**model, "cue_statuses": ["gaze", "none", "gesture"]})


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_with_a_10x_crowd_reacting_to_cues_csf_mm_ml_beats_csf_ml(seed):
    # benchmarks/cues_bench.py measures this on 12 seeds (docs/performance.md); the margin
    # there is 8 % or more in every seed at cue strength 0.5.
    study = simulate_study(seed=seed, n_participants=1580, cues=True, cue_strength=0.5)
    result = evaluate(study.linguistic, study.responses, cues=study.cues, bootstrap=0)
    scores = result.probabilistic.scores
    assert scores["csf_mm_ml"].log_loss_majority <= 0.95 * scores["csf_ml"].log_loss_majority
    assert result.accuracy["csf_mm_ml"].accuracy >= result.accuracy["csf_ml"].accuracy


def test_with_training_studies_the_multimodal_models_are_compared_with_the_loo_twins():
    from modeling.engine.evaluation import TrainingSet

    train = simulate_study(seed=1)
    study = simulate_study(seed=2, cues=True, cue_strength=0.5)
    result = evaluate(
        study.linguistic,
        study.responses,
        cues=study.cues,
        bootstrap=0,
        train=[TrainingSet(train.linguistic, train.responses, "a", "x")],
    )
    assert result.models[-4:] == MULTIMODAL_MODELS
    section = result.summary().as_markdown().split("## Does adding cues help?")[1]
    assert "| ML-model, leave-one-out on the test study |" in section
    assert "| ML-model (CSF, maximum likelihood) |" not in section.split("The table with cues")[0]
