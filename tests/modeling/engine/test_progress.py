"""The engine's progress callback: calls in order, right totals, and no number changed."""

import json

from modeling.engine import simulate_study
from modeling.engine.evaluation import evaluate
from modeling.engine.plan import design_from_simulator, plan_power


def _stages(calls):
    stages = {}
    for done, total, stage in calls:
        stages.setdefault(stage, []).append((done, total))
    return stages


def test_evaluation_reports_folds_and_replicates_in_order_with_their_totals():
    study = simulate_study(seed=3, n_monologues=3, n_utterances=3, n_objects=4, n_participants=120)
    calls = []
    evaluate(study.linguistic, study.responses, bootstrap=250, progress=lambda *a: calls.append(a))
    stages = _stages(calls)
    assert list(stages) == ["csf_ml folds", "bootstrap replicates"]
    folds, replicates = stages["csf_ml folds"], stages["bootstrap replicates"]
    assert {total for _, total in folds} == {12}  # 3 monologues x 4 objects
    assert folds[-1] == (12, 12)
    assert [done for done, _ in replicates] == [100, 200, 250]
    assert {total for _, total in replicates} == {250}
    for series in stages.values():
        done = [d for d, _ in series]
        assert done == sorted(done) and all(0 < d <= t for d, t in series)


def test_progress_changes_no_number():
    study = simulate_study(seed=4, n_monologues=2, n_utterances=4, n_objects=3, n_participants=90)
    quiet = evaluate(study.linguistic, study.responses, bootstrap=345, seed=2).to_dict()
    watched = evaluate(
        study.linguistic, study.responses, bootstrap=345, seed=2, progress=lambda *a: None
    ).to_dict()
    assert json.dumps(watched, sort_keys=True) == json.dumps(quiet, sort_keys=True)


def test_no_bootstrap_reports_no_replicates():
    study = simulate_study(seed=5, n_monologues=2, n_utterances=3, n_objects=3, n_participants=60)
    calls = []
    evaluate(study.linguistic, study.responses, bootstrap=0, progress=lambda *a: calls.append(a))
    assert "bootstrap replicates" not in _stages(calls)


def test_plan_reports_every_simulated_study_of_grid_times_replicates():
    design = design_from_simulator(seed=0)
    calls = []
    quiet = plan_power(design, grid=[2, 4], replicates=3, seed=1)
    watched = plan_power(
        design, grid=[2, 4], replicates=3, seed=1, progress=lambda *a: calls.append(a)
    )
    assert [(done, total) for done, total, _ in calls] == [(k, 6) for k in range(1, 7)]
    assert [stage for *_, stage in calls] == ["2 per cell"] * 3 + ["4 per cell"] * 3
    assert watched.to_dict() == quiet.to_dict()
