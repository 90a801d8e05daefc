"""The evaluation protocol implemented naively and literally, as the fast path's yardstick."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy.stats import binomtest
from scipy.stats import chi2 as chi2_distribution

# Every pair of datapoints from adjacent prefixes is enumerated and the table is retrained from
# scratch for every fold, as the paper words it; no code is shared with the fast path, so tests
# comparing the two check the protocol rather than one implementation against itself.
STATUSES = ("I", "A", "F")
MODEL_ORDER = ("csf_uniform", "csf_informed", "fsm", "random", "always_f")
FSM_NEXT = {
    "W": {("I", 0): "F", ("A", 0): "F", ("F", 0): "F"},
    "D": {("I", 0): "A", ("A", 0): "F", ("F", 0): "F"},
}


def _text(value) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    return str(value).strip()


def _chosen(value) -> set[str]:
    if isinstance(value, (list, tuple, set, np.ndarray)):
        return {str(v).strip() for v in value if str(v).strip()}
    return {part.strip() for part in _text(value).split(";") if part.strip()}


def _passed(value) -> bool:
    return _text(value).lower() in {"true", "1", "yes", "1.0"}


def _code(q1: str, q2: set[str], obj: str, q1_only: str) -> str | None:
    if q1 == obj:
        if q1_only == "exclude" and obj not in q2:
            return None
        return "I"
    return "A" if obj in q2 else "F"


def _argmax(values: list[float]) -> int:
    best = max(values)
    for k, value in enumerate(values):
        if value >= best - 1e-9:
            return k
    raise AssertionError("unreachable")


def _holm(pvalues: list[float]) -> list[float]:
    order = sorted(range(len(pvalues)), key=lambda i: pvalues[i])
    adjusted = [0.0] * len(pvalues)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(pvalues) - rank) * pvalues[i]))
        adjusted[i] = running
    return adjusted


def evaluate_naive(
    linguistic: pd.DataFrame,
    responses: pd.DataFrame,
    *,
    seed: int = 0,
    alpha: float = 0.0,
    fsm: str = "W",
    q1_only: str = "in_focus",
) -> dict:
    """Return the protocol's required evaluation fields, computed the slow, literal way."""
    p_l: dict[tuple[str, int, str], list[float]] = {}
    length: dict[str, int] = {}
    for row in linguistic.itertuples(index=False):
        m, t, o = _text(row.monologue), int(float(row.utterance)), _text(row.object)
        p_l[(m, t, o)] = [float(row.N), float(row.M), float(row.T)]
        length[m] = max(length.get(m, 0), t)
    monologues = sorted(length)
    objects = sorted({o for (_, _, o) in p_l})

    heard: dict[tuple[str, int], list[dict[str, str | None]]] = {}
    n_participants = n_excluded = 0
    for row in responses.itertuples(index=False):
        if not _passed(row.attention_passed):
            n_excluded += 1
            continue
        n_participants += 1
        q1, q2 = _text(row.q1), _chosen(row.q2)
        codes = {o: _code(q1, q2, o, q1_only) for o in objects}
        heard.setdefault((_text(row.monologue), int(float(row.prefix))), []).append(codes)

    def train(skip_m: str | None, skip_o: str | None) -> tuple[list, list]:
        counts = [[[0.0] * 3 for _ in range(3)] for _ in range(3)]
        for m in monologues:
            if m == skip_m:
                continue
            for o in objects:
                if o == skip_o:
                    continue
                for t in range(2, length[m] + 1):
                    for before in heard.get((m, t - 1), []):
                        if before[o] is None:
                            continue
                        for after in heard.get((m, t), []):
                            if after[o] is None:
                                continue
                            for ling in range(3):
                                counts[STATUSES.index(before[o])][ling][
                                    STATUSES.index(after[o])
                                ] += p_l[(m, t, o)][ling]
        table = [[[0.0] * 3 for _ in range(3)] for _ in range(3)]
        for a in range(3):
            for ling in range(3):
                total = sum(counts[a][ling]) + 3 * alpha
                for s in range(3):
                    table[a][ling][s] = (counts[a][ling][s] + alpha) / total if total > 0 else 1 / 3
        return counts, table

    def run(table, prior, m, o) -> list[list[float]]:
        belief, out = list(prior), []
        for t in range(1, length[m] + 1):
            raw = [0.0, 0.0, 0.0]
            for a in range(3):
                for ling in range(3):
                    for s in range(3):
                        raw[s] += belief[a] * p_l[(m, t, o)][ling] * table[a][ling][s]
            total = sum(raw)
            belief = [x / total for x in raw]
            out.append(belief)
        return out

    fsm_table = [[[0.0] * 3 for _ in range(3)] for _ in range(3)]
    for a, previous in enumerate(STATUSES):
        fsm_table[a][2][0] = 1.0  # topic -> in focus
        fsm_table[a][1][1] = 1.0  # mentioned -> activated
        fsm_table[a][0][STATUSES.index(FSM_NEXT[fsm][(previous, 0)])] = 1.0

    predictions = []
    for m in monologues:
        for o in objects:
            _, table = train(m, o)
            runs = {
                "csf_uniform": run(table, [1 / 3, 1 / 3, 1 / 3], m, o),
                "csf_informed": run(table, [0.05, 0.10, 0.85], m, o),
                "fsm": run(fsm_table, [0.0, 0.0, 1.0], m, o),
            }
            for t in range(1, length[m] + 1):
                votes = [0, 0, 0]
                for codes in heard.get((m, t), []):
                    if codes[o] is not None:
                        votes[STATUSES.index(codes[o])] += 1
                if sum(votes) == 0:
                    continue
                beliefs = {name: runs[name][t - 1] for name in runs}
                predictions.append(
                    {
                        "monologue": m,
                        "object": o,
                        "utterance": t,
                        "truth": STATUSES[_argmax(votes)],
                        "n_responses": sum(votes),
                        "predicted": {name: STATUSES[_argmax(b)] for name, b in beliefs.items()},
                        "beliefs": beliefs,
                    }
                )
    draws = np.random.default_rng(seed).integers(0, 3, size=len(predictions))
    for prediction, draw in zip(predictions, draws, strict=True):
        prediction["predicted"]["random"] = STATUSES[int(draw)]
        prediction["predicted"]["always_f"] = "F"

    hits = {name: [p["predicted"][name] == p["truth"] for p in predictions] for name in MODEL_ORDER}
    accuracy = {}
    for name in MODEL_ORDER:
        correct, n = sum(hits[name]), len(hits[name])
        interval = binomtest(correct, n).proportion_ci(confidence_level=0.95, method="exact")
        accuracy[name] = {
            "correct": correct,
            "n": n,
            "accuracy": correct / n,
            "ci95": [float(interval.low), float(interval.high)],
        }
    comparisons = []
    for i, a in enumerate(MODEL_ORDER):
        for b in MODEL_ORDER[i + 1 :]:
            pairs = list(zip(hits[a], hits[b], strict=True))
            n_ss = sum(1 for x, y in pairs if x and y)
            n_sf = sum(1 for x, y in pairs if x and not y)
            n_fs = sum(1 for x, y in pairs if not x and y)
            n_ff = sum(1 for x, y in pairs if not x and not y)
            discordant = n_sf + n_fs
            chi2 = (abs(n_sf - n_fs) - 1) ** 2 / discordant if discordant else 0.0
            p = float(chi2_distribution.sf(chi2, 1)) if chi2 > 0 else 1.0
            exact = binomtest(n_sf, discordant, 0.5).pvalue if discordant else 1.0
            comparisons.append(
                {
                    "a": a,
                    "b": b,
                    "n_ss": n_ss,
                    "n_sf": n_sf,
                    "n_fs": n_fs,
                    "n_ff": n_ff,
                    "chi2": chi2,
                    "p": p,
                    "p_exact": float(exact),
                }
            )
    for comparison, adjusted in zip(
        comparisons, _holm([c["p_exact"] for c in comparisons]), strict=True
    ):
        comparison["p_exact_holm"] = adjusted
    counts, table = train(None, None)
    return {
        "models": list(MODEL_ORDER),
        "predictions": predictions,
        "accuracy": accuracy,
        "comparisons": comparisons,
        "table": table,
        "counts": counts,
        "n_participants": n_participants,
        "n_excluded": n_excluded,
    }


# ---------------------------------------------------------------------------------------------
# csf_ml (protocol 2, steps 13-18), naively: Python loops over sequences and utterances, a
# softmax over all three logits per row, and every fold refitted from uniform (cold start).


def _softmax(logits: list[float]) -> list[float]:
    top = max(logits)
    e = [math.exp(x - top) for x in logits]
    total = sum(e)
    return [x / total for x in e]


def ml_log_likelihood_naive(table, prior, sequences) -> float:
    """Return the data term of step 16; sequences are lists of (p_l, counts) per utterance."""
    total = 0.0
    for steps in sequences:
        belief = list(prior)
        for p_l, counts in steps:
            belief = [
                sum(
                    belief[a] * p_l[ling] * table[a][ling][s] for a in range(3) for ling in range(3)
                )
                for s in range(3)
            ]
            for s in range(3):
                if counts[s] > 0:
                    total += counts[s] * (math.log(belief[s]) if belief[s] > 0 else -math.inf)
    return total


def fit_ml_naive(sequences, *, ml_alpha: float = 0.0, tol: float = 1e-10, gtol: float = 1e-8):
    """Return (table, prior, objective) maximising step 16 from uniform, by L-BFGS-B.

    sequences: list of sequences, each a list of (p_l, counts) for utterances 1..t_last, where
    t_last is the sequence's last utterance with a participant.
    """
    from scipy.optimize import minimize

    present = [any(p_l[ling] > 0 for steps in sequences for p_l, _ in steps) for ling in range(3)]
    rows = [(a, ling) for a in range(3) for ling in range(3) if present[ling]]

    def unpack(x):
        table = [[[1 / 3] * 3 for _ in range(3)] for _ in range(3)]
        for k, (a, ling) in enumerate(rows):
            table[a][ling] = _softmax(list(x[3 * k : 3 * k + 3]))
        return table, _softmax(list(x[3 * len(rows) :]))

    def negative(x):
        table, prior = unpack(x)
        value = 0.0
        g_table = [[[0.0] * 3 for _ in range(3)] for _ in range(3)]
        g_prior = [0.0] * 3
        for steps in sequences:
            beliefs = [list(prior)]
            for p_l, _counts in steps:
                b = beliefs[-1]
                beliefs.append(
                    [
                        sum(
                            b[a] * p_l[ling] * table[a][ling][s]
                            for a in range(3)
                            for ling in range(3)
                        )
                        for s in range(3)
                    ]
                )
            adjoint = [0.0] * 3
            for t in range(len(steps), 0, -1):
                p_l, counts = steps[t - 1]
                b = beliefs[t]
                for s in range(3):
                    if counts[s] > 0:
                        value += counts[s] * math.log(max(b[s], 1e-300))
                        adjoint[s] += counts[s] / max(b[s], 1e-300)
                before = beliefs[t - 1]
                for a in range(3):
                    for ling in range(3):
                        for s in range(3):
                            g_table[a][ling][s] += before[a] * p_l[ling] * adjoint[s]
                adjoint = [
                    sum(
                        p_l[ling] * table[a][ling][s] * adjoint[s]
                        for ling in range(3)
                        for s in range(3)
                    )
                    for a in range(3)
                ]
            for a in range(3):
                g_prior[a] += adjoint[a]
        grad = []
        for a, ling in rows:
            p, g = table[a][ling], g_table[a][ling]
            inner = sum(pk * gk for pk, gk in zip(p, g, strict=True))
            value += ml_alpha * sum(math.log(max(pk, 1e-300)) for pk in p)
            grad += [
                pk * (gk - inner) + ml_alpha * (1 - 3 * pk) for pk, gk in zip(p, g, strict=True)
            ]
        inner = sum(pk * gk for pk, gk in zip(prior, g_prior, strict=True))
        value += ml_alpha * sum(math.log(max(pk, 1e-300)) for pk in prior)
        grad += [
            pk * (gk - inner) + ml_alpha * (1 - 3 * pk)
            for pk, gk in zip(prior, g_prior, strict=True)
        ]
        return -value, -np.asarray(grad)

    result = minimize(
        negative,
        np.zeros(3 * len(rows) + 3),
        jac=True,
        method="L-BFGS-B",
        options={"ftol": tol, "gtol": gtol, "maxiter": 20_000, "maxfun": 40_000},
    )
    table, prior = unpack(result.x)
    return table, prior, -float(result.fun)


def ml_folds_naive(
    linguistic: pd.DataFrame,
    responses: pd.DataFrame,
    *,
    ml_alpha: float = 0.0,
    folds: list[tuple[str, str]] | None = None,
):
    """Return {(monologue, object): (table, prior, objective)} fitted cold for every fold.

    Also returns the full-data fit under the key None; ``folds`` limits the folds fitted.
    """
    p_l: dict[tuple[str, int, str], list[float]] = {}
    length: dict[str, int] = {}
    for row in linguistic.itertuples(index=False):
        m, t, o = _text(row.monologue), int(float(row.utterance)), _text(row.object)
        p_l[(m, t, o)] = [float(row.N), float(row.M), float(row.T)]
        length[m] = max(length.get(m, 0), t)
    monologues = sorted(length)
    objects = sorted({o for (_, _, o) in p_l})
    votes: dict[tuple[str, int, str], list[int]] = {}
    for row in responses.itertuples(index=False):
        if not _passed(row.attention_passed):
            continue
        m, t = _text(row.monologue), int(float(row.prefix))
        q1, q2 = _text(row.q1), _chosen(row.q2)
        for o in objects:
            code = _code(q1, q2, o, "in_focus")
            counts = votes.setdefault((m, t, o), [0, 0, 0])
            counts[STATUSES.index(code)] += 1

    def sequence(m, o):
        observed = [t for t in range(1, length[m] + 1) if sum(votes.get((m, t, o), [0])) > 0]
        if not observed:
            return None
        return [
            (p_l[(m, t, o)], votes.get((m, t, o), [0, 0, 0])) for t in range(1, observed[-1] + 1)
        ]

    fits = {}
    everything = {(m, o): sequence(m, o) for m in monologues for o in objects}
    keys = [(m, o) for m in monologues for o in objects] if folds is None else list(folds)
    for key in [None, *keys]:
        data = [
            s
            for (m, o), s in everything.items()
            if s is not None and (key is None or (m != key[0] and o != key[1]))
        ]
        fits[key] = fit_ml_naive(data, ml_alpha=ml_alpha)
    return fits
