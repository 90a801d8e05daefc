"""The fast path (histograms, count subtraction) equals the literal pair-enumerating protocol."""

import numpy as np
import pandas as pd
import pytest

from modeling.engine import evaluate
from modeling.engine.comparison import holm
from modeling.engine.reference import evaluate_naive

SOFT = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (0.5, 0.5, 0), (1 / 3, 1 / 3, 1 / 3), (0, 0.5, 0.5)]


def random_study(seed: int) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Return a random study: uneven lengths, soft and tied p_L, empty cells, exclusions."""
    rng = np.random.default_rng(seed)
    n_monologues = int(rng.integers(1, 5))
    n_objects = int(rng.integers(1, 5))
    lengths = rng.integers(1, 6, size=n_monologues)
    objects = [f"obj{k}" for k in rng.permutation(n_objects)]
    rows = []
    for m in range(n_monologues):
        for t in range(1, lengths[m] + 1):
            for o in objects:
                rows.append((f"mono{m}", t, o, *SOFT[rng.integers(len(SOFT))]))
    linguistic = pd.DataFrame(rows, columns=["monologue", "utterance", "object", "N", "M", "T"])

    participants = []
    for p in range(int(rng.integers(5, 60))):
        m = int(rng.integers(n_monologues))
        # Skip some prefixes entirely so that some cells stay empty.
        prefix = int(rng.integers(1, lengths[m] + 1))
        if prefix == 2 and rng.random() < 0.5:
            prefix = 1
        q1 = objects[rng.integers(n_objects)] if rng.random() < 0.7 else ""
        q2 = [o for o in objects if rng.random() < 0.35]
        participants.append(
            (f"p{p}", f"mono{m}", prefix, q1, ";".join(q2), bool(rng.random() > 0.1))
        )
    responses = pd.DataFrame(
        participants,
        columns=["participant", "monologue", "prefix", "q1", "q2", "attention_passed"],
    )
    if not responses["attention_passed"].any():
        responses.loc[0, "attention_passed"] = True
    return linguistic, responses


def assert_same(fast: dict, naive: dict) -> None:
    """Check every field of protocol 1; fast may add protocol 2's models after naive's.

    p_exact_holm is the one value protocol 2 changes: it adjusts over all pairs, the new
    models' included, so it is checked against Holm over fast's own pairs.
    """
    np.testing.assert_allclose(fast["counts"], naive["counts"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(fast["table"], naive["table"], rtol=1e-12, atol=1e-12)
    assert fast["models"][: len(naive["models"])] == naive["models"]
    assert (fast["n_participants"], fast["n_excluded"]) == (
        naive["n_participants"],
        naive["n_excluded"],
    )
    assert len(fast["predictions"]) == len(naive["predictions"])
    for f, n in zip(fast["predictions"], naive["predictions"], strict=True):
        for key in ("monologue", "object", "utterance", "truth", "n_responses"):
            assert f[key] == n[key], (key, f, n)
        for model, status in n["predicted"].items():
            assert f["predicted"][model] == status, (model, f, n)
        for model, belief in n["beliefs"].items():
            assert f["beliefs"][model] == pytest.approx(belief, abs=1e-12)
    for model in naive["models"]:
        f, n = fast["accuracy"][model], naive["accuracy"][model]
        assert (f["correct"], f["n"]) == (n["correct"], n["n"])
        assert f["ci95"] == pytest.approx(n["ci95"], abs=1e-9)
    fast_pairs = {(c["a"], c["b"]): c for c in fast["comparisons"]}
    for n in naive["comparisons"]:
        f = fast_pairs[(n["a"], n["b"])]
        for key in ("n_ss", "n_sf", "n_fs", "n_ff"):
            assert f[key] == n[key]
        for key in ("chi2", "p", "p_exact"):
            assert f[key] == pytest.approx(n[key], rel=1e-9, abs=1e-15)
        if len(fast["comparisons"]) == len(naive["comparisons"]):
            assert f["p_exact_holm"] == pytest.approx(n["p_exact_holm"], rel=1e-9, abs=1e-15)
    expected = holm([c["p_exact"] for c in fast["comparisons"]])
    assert [c["p_exact_holm"] for c in fast["comparisons"]] == pytest.approx(expected.tolist())


@pytest.mark.parametrize("seed", range(30))
@pytest.mark.parametrize(
    ("q1_only", "fsm", "alpha"), [("in_focus", "W", 0.0), ("exclude", "D", 0.5)]
)
def test_fast_equals_naive_on_random_studies(seed, q1_only, fsm, alpha):
    linguistic, responses = random_study(seed)
    options = {"seed": seed, "alpha": alpha, "fsm": fsm, "q1_only": q1_only}
    fast = evaluate(linguistic, responses, bootstrap=0, **options).to_dict()
    assert_same(fast, evaluate_naive(linguistic, responses, **options))


def test_fast_equals_naive_on_a_simulated_paper_size_study():
    from modeling.engine import simulate_study

    study = simulate_study(seed=11, n_utterances=[3, 5, 4, 2])
    fast = evaluate(study.linguistic, study.responses, bootstrap=0).to_dict()
    assert_same(fast, evaluate_naive(study.linguistic, study.responses))
    assert len(fast["predictions"]) == 8 * (3 + 5 + 4 + 2)
