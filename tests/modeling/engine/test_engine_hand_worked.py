"""A tiny study worked out by hand: histograms, counts, table, fold beliefs and predictions.

Two monologues (m1: 2 utterances, m2: 3), two objects (a, b), eight included participants and
one excluded. Every number below was derived on paper from docs/design.md protocol steps 2-12.
"""

from fractions import Fraction as Fr

import numpy as np
import pandas as pd
import pytest

from modeling.engine import evaluate
from modeling.engine.inputs import parse_inputs
from modeling.engine.study import study_arrays

LINGUISTIC = pd.DataFrame(
    [
        # monologue, utterance, object, N, M, T
        ("m1", 1, "a", 0, 0, 1),
        ("m1", 1, "b", 1, 0, 0),
        ("m1", 2, "a", 1, 0, 0),
        ("m1", 2, "b", 0, 1, 0),
        ("m2", 1, "a", 0, 1, 0),
        ("m2", 1, "b", 1, 0, 0),
        ("m2", 2, "a", 1, 0, 0),
        ("m2", 2, "b", 0, 0, 1),
        ("m2", 3, "a", 0.5, 0.5, 0),
        ("m2", 3, "b", 1, 0, 0),
    ],
    columns=["monologue", "utterance", "object", "N", "M", "T"],
)

RESPONSES = pd.DataFrame(
    [
        # participant, monologue, prefix, q1, q2, attention  -> codes (a, b)
        ("P1", "m1", 1, "a", "a", True),  # I, F
        ("P2", "m1", 1, "a", "", True),  # I, F  (a dropped under q1_only="exclude")
        ("P3", "m1", 2, "b", "b", True),  # F, I
        ("P4", "m1", 2, "", "a;b", True),  # A, A
        ("P5", "m2", 1, "", "a", True),  # A, F
        ("P6", "m2", 2, "b", "b", True),  # F, I
        ("P7", "m2", 2, "b", "a;b", True),  # A, I
        ("P8", "m2", 3, "a", "a", True),  # I, F
        ("P9", "m1", 1, "b", "", False),  # excluded by the attention check
    ],
    columns=["participant", "monologue", "prefix", "q1", "q2", "attention_passed"],
)

I, A, F = 0, 1, 2  # noqa: E741 - the paper's status letters
N, M, T = 0, 1, 2


def test_histograms():
    study = study_arrays(*parse_inputs(LINGUISTIC, RESPONSES))
    expected = np.zeros((2, 3, 2, 3), dtype=int)  # monologue, prefix - 1, object, status
    expected[0, 0, 0] = [2, 0, 0]  # m1 prefix 1, a: I I
    expected[0, 0, 1] = [0, 0, 2]  # b: F F
    expected[0, 1, 0] = [0, 1, 1]  # m1 prefix 2, a: F A
    expected[0, 1, 1] = [1, 1, 0]  # b: I A
    expected[1, 0, 0] = [0, 1, 0]  # m2 prefix 1, a: A
    expected[1, 0, 1] = [0, 0, 1]  # b: F
    expected[1, 1, 0] = [0, 1, 1]  # m2 prefix 2, a: F A
    expected[1, 1, 1] = [2, 0, 0]  # b: I I
    expected[1, 2, 0] = [1, 0, 0]  # m2 prefix 3, a: I
    expected[1, 2, 1] = [0, 0, 1]  # b: F
    np.testing.assert_array_equal(study.histograms, expected)
    assert (study.n_participants, study.n_excluded) == (8, 1)


def test_counts_and_table():
    result = evaluate(LINGUISTIC, RESPONSES, bootstrap=0).to_dict()
    counts = np.zeros((3, 3, 3))
    # (m1, a): prefix 1 I x2 -> utterance 2 N -> prefix 2 {F, A}
    counts[I, N, F] += 2
    counts[I, N, A] += 2
    # (m1, b): F x2 -> M -> {I, A}
    counts[F, M, I] += 2
    counts[F, M, A] += 2
    # (m2, a): A -> N -> {F, A}; then {F, A} -> (N .5, M .5) -> I
    counts[A, N, F] += 1
    counts[A, N, A] += 1
    counts[F, N, I] += 0.5
    counts[F, M, I] += 0.5
    counts[A, N, I] += 0.5
    counts[A, M, I] += 0.5
    # (m2, b): F -> T -> {I, I}; then {I, I} -> N -> F
    counts[F, T, I] += 2
    counts[I, N, F] += 2
    np.testing.assert_allclose(result["counts"], counts)

    third = [1 / 3] * 3
    table = [
        [[0, 1 / 3, 2 / 3], third, third],  # (I, N) = 0, 2, 4 of 6
        [[0.2, 0.4, 0.4], [1, 0, 0], third],  # (A, N) = .5, 1, 1 of 2.5; (A, M) = .5, 0, 0
        [[1, 0, 0], [5 / 9, 4 / 9, 0], [1, 0, 0]],  # (F, M) = 2.5, 2, 0 of 4.5
    ]
    np.testing.assert_allclose(result["table"], table)


def _f(*values):
    return [float(Fr(v)) for v in values]


# Beliefs after each utterance, from each fold's table (step 8):
# fold (m1, a) keeps only (m2, b): (F,T) -> I, (I,N) -> F, other rows uniform;
# fold (m1, b) keeps only (m2, a); fold (m2, a) only (m1, b); fold (m2, b) only (m1, a).
UNIFORM = {
    ("m1", "a"): [_f("5/9", "2/9", "2/9"), _f("4/27", "4/27", "19/27")],
    ("m1", "b"): [_f("23/45", "11/45", "11/45"), _f("89/135", "23/135", "23/135")],
    ("m2", "a"): [
        _f("7/18", "7/18", "4/18"),
        _f("1/3", "1/3", "1/3"),
        _f("13/36", "13/36", "10/36"),
    ],
    ("m2", "b"): [_f("4/18", "7/18", "7/18"), _f("1/3", "1/3", "1/3"), _f("4/18", "7/18", "7/18")],
}
INFORMED = {
    ("m1", "a"): [_f("9/10", "1/20", "1/20"), _f("1/30", "1/30", "28/30")],
    ("m1", "b"): [_f("266/300", "17/300", "17/300"), _f("368/900", "266/900", "266/900")],
    ("m2", "a"): [
        _f("19/40", "19/40", "1/20"),
        _f("1/3", "1/3", "1/3"),
        _f("13/36", "13/36", "10/36"),
    ],
    ("m2", "b"): [
        _f("19/60", "41/120", "41/120"),
        _f("1/3", "1/3", "1/3"),
        _f("4/18", "7/18", "7/18"),
    ],
}
# (monologue, object, utterance): truth, U-model, I-model, FSM. Ties go to I, then A (step 6/7).
EXPECTED = [
    ("m1", "a", 1, "I", 2, "I", "I", "I"),
    ("m1", "a", 2, "A", 2, "F", "F", "F"),  # truth F/A tie -> A
    ("m1", "b", 1, "F", 2, "I", "I", "F"),
    ("m1", "b", 2, "I", 2, "I", "I", "A"),  # truth I/A tie -> I
    ("m2", "a", 1, "A", 1, "I", "I", "A"),  # U: I/A tie at 7/18 -> I
    ("m2", "a", 2, "A", 2, "I", "I", "F"),
    ("m2", "a", 3, "I", 1, "I", "I", "A"),  # FSM: (0, .5, .5) -> A
    ("m2", "b", 1, "F", 1, "A", "A", "F"),
    ("m2", "b", 2, "I", 2, "I", "I", "I"),
    ("m2", "b", 3, "F", 1, "A", "A", "F"),
]


def test_predictions_and_beliefs():
    result = evaluate(LINGUISTIC, RESPONSES, bootstrap=0).to_dict()
    predictions = result["predictions"]
    assert len(predictions) == len(EXPECTED)
    for record, (m, o, t, truth, n, u, i, fsm) in zip(predictions, EXPECTED, strict=True):
        assert (record["monologue"], record["object"], record["utterance"]) == (m, o, t)
        assert (record["truth"], record["n_responses"]) == (truth, n)
        assert record["predicted"]["csf_uniform"] == u
        assert record["predicted"]["csf_informed"] == i
        assert record["predicted"]["fsm"] == fsm
        assert record["predicted"]["always_f"] == "F"
        assert record["beliefs"]["csf_uniform"] == pytest.approx(UNIFORM[(m, o)][t - 1])
        assert record["beliefs"]["csf_informed"] == pytest.approx(INFORMED[(m, o)][t - 1])
    draws = np.random.default_rng(0).integers(0, 3, size=10)
    assert [r["predicted"]["random"] for r in predictions] == ["IAF"[d] for d in draws]


def test_accuracy_and_comparison():
    result = evaluate(LINGUISTIC, RESPONSES, bootstrap=0).to_dict()
    correct = {m: result["accuracy"][m]["correct"] for m in result["models"]}
    assert {k: correct[k] for k in ("csf_uniform", "csf_informed", "fsm", "always_f")} == {
        "csf_uniform": 4,
        "csf_informed": 4,
        "fsm": 6,
        "always_f": 3,
    }
    u_fsm = next(c for c in result["comparisons"] if (c["a"], c["b"]) == ("csf_uniform", "fsm"))
    assert (u_fsm["n_ss"], u_fsm["n_sf"], u_fsm["n_fs"], u_fsm["n_ff"]) == (2, 2, 4, 2)
    assert u_fsm["chi2"] == pytest.approx(1 / 6)  # (|2 - 4| - 1)^2 / 6
    assert result["n_participants"] == 8 and result["n_excluded"] == 1


def test_q1_only_exclude_drops_the_q1_without_q2_datapoint():
    result = evaluate(LINGUISTIC, RESPONSES, bootstrap=0, q1_only="exclude").to_dict()
    first = result["predictions"][0]
    assert (first["monologue"], first["object"], first["utterance"]) == ("m1", "a", 1)
    assert first["n_responses"] == 1 and first["crowd"] == [1, 0, 0]
    assert result["n_datapoints_dropped"] == 1


def test_metrics_beyond_the_paper():
    result = evaluate(LINGUISTIC, RESPONSES, bootstrap=0).to_dict()
    # FSM (truth, predicted): (I,I) (A,F) (F,F) (I,A) (A,A) (A,F) (I,A) (F,F) (I,I) (F,F)
    assert result["confusion"]["matrices"]["fsm"] == [[2, 2, 0], [0, 1, 2], [0, 0, 3]]
    fsm = result["per_status"]["fsm"]
    assert (fsm["I"]["precision"], fsm["I"]["recall"]) == (1.0, 0.5)
    assert (fsm["A"]["precision"], fsm["A"]["recall"]) == pytest.approx((1 / 3, 1 / 3))
    assert (fsm["F"]["precision"], fsm["F"]["recall"]) == pytest.approx((3 / 5, 1.0))
    assert result["macro_f1"]["fsm"] == pytest.approx((2 / 3 + 1 / 3 + 3 / 4) / 3)
    by_utterance = [(r["correct"], r["n"]) for r in result["accuracy_by_utterance"]["fsm"]]
    assert by_utterance == [(4, 4), (1, 4), (1, 2)]
    # Argmax of p_L, ties to N: m2 utterance 3 object a (.5, .5, 0) counts as N.
    by_status = result["accuracy_by_linguistic"]["fsm"]
    assert [(by_status[s]["correct"], by_status[s]["n"]) for s in "NMT"] == [(3, 6), (1, 2), (2, 2)]
    # Always-F's one-hot belief smoothed by epsilon = .01: F gets .99 + .01/3, I and A .01/3.
    scores = result["probabilistic"]["scores"]["always_f"]
    expected = -(3 * np.log(0.99 + 0.01 / 3) + 7 * np.log(0.01 / 3)) / 10
    assert scores["log_loss_majority"] == pytest.approx(expected)
    assert scores["brier_majority"] == pytest.approx(7 * 2 / 10)
