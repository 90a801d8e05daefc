"""Protocol 3 steps 22-23 implemented naively and literally, as the engine's yardstick in tests.

Nested loops over intervals, participants' pairs and symbols, a table retrained from scratch for
every fold, no histograms and no code shared with the engine: a test comparing the two checks
the protocol rather than one implementation against itself.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy.optimize import minimize

STATUSES = ("I", "A", "F")
CUES = ("none", "gaze", "gesture")
# The nine symbols (l, c), l-major: (N, none), (N, gaze), ..., (T, gesture).
SYMBOLS = [(ling, cue) for ling in range(3) for cue in range(3)]


def _text(value) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    return str(value).strip()


def cues_naive(intervals, *, annotators, objects, steps) -> dict:
    """Return step 22's p_C per (step, object): per annotator gesture, else gaze, else none.

    ``intervals`` are (annotator, object, kind, start, end) tuples; ``steps`` (start, end)
    pairs, step 1 first.
    """
    out = {}
    for t, (step_start, step_end) in enumerate(steps, start=1):
        for obj in objects:
            votes = [0, 0, 0]
            for annotator in annotators:
                gaze = gesture = False
                for who, target, kind, start, end in intervals:
                    if who != annotator or target != obj:
                        continue
                    overlap = min(end, step_end) - max(start, step_start)
                    if overlap > 0 and kind == "gesture":
                        gesture = True
                    if overlap > 0 and kind == "gaze":
                        gaze = True
                votes[2 if gesture else 1 if gaze else 0] += 1
            n = len(annotators)
            out[(t, obj)] = [v / n for v in votes] if n else [1.0, 0.0, 0.0]
    return out


def _study(linguistic: pd.DataFrame, responses: pd.DataFrame, cues: pd.DataFrame):
    """Return p_L, p_C, lengths, monologues, objects and each cell's participants' codes."""
    p_l, p_c, length = {}, {}, {}
    for row in linguistic.itertuples(index=False):
        m, t, o = _text(row.monologue), int(float(row.utterance)), _text(row.object)
        values = [float(row.N), float(row.M), float(row.T)]
        p_l[(m, t, o)] = [v / sum(values) for v in values]
        length[m] = max(length.get(m, 0), t)
    for row in cues.itertuples(index=False):
        m, t, o = _text(row.monologue), int(float(row.utterance)), _text(row.object)
        values = [float(row.none), float(row.gaze), float(row.gesture)]
        p_c[(m, t, o)] = [v / sum(values) for v in values]
    monologues = sorted(length)
    objects = sorted({o for (_, _, o) in p_l})
    heard: dict[tuple[str, int], list[dict[str, str]]] = {}
    for row in responses.itertuples(index=False):
        if _text(row.attention_passed).lower() not in {"true", "1", "yes", "1.0"}:
            continue
        q1 = _text(row.q1)
        q2 = {part.strip() for part in _text(row.q2).split(";") if part.strip()}
        codes = {o: "I" if q1 == o else "A" if o in q2 else "F" for o in objects}
        heard.setdefault((_text(row.monologue), int(float(row.prefix))), []).append(codes)
    return p_l, p_c, length, monologues, objects, heard


def _joint(p_l, p_c, key) -> list[float]:
    return [p_l[key][ling] * p_c[key][cue] for ling, cue in SYMBOLS]


def _run(table, prior, observations) -> list[list[float]]:
    """Return step 6's beliefs over a list of 9-symbol observations (a zero-sum step keeps b)."""
    belief, out = list(prior), []
    for p in observations:
        raw = [0.0, 0.0, 0.0]
        for a in range(3):
            for j in range(9):
                for s in range(3):
                    raw[s] += belief[a] * p[j] * table[a][j][s]
        total = sum(raw)
        if total > 0:
            belief = [x / total for x in raw]
        out.append(list(belief))
    return out


def fsm_mm_naive() -> list:
    """Return fsm_mm's table: T -> I, else gesture or gaze -> A, else M -> A, else N -> F."""
    table = [[[0.0] * 3 for _ in range(9)] for _ in range(3)]
    for a in range(3):
        for j, (ling, cue) in enumerate(SYMBOLS):
            status = 0 if ling == 2 else 1 if cue > 0 or ling == 1 else 2
            table[a][j][status] = 1.0
    return table


def evaluate_mm_naive(linguistic, responses, cues, *, alpha: float = 0.0) -> dict:
    """Return counts_mm, table_mm and every prediction's csf_mm_uniform/informed, fsm_mm beliefs."""
    p_l, p_c, length, monologues, objects, heard = _study(linguistic, responses, cues)

    def train(skip_m, skip_o):
        counts = [[[0.0] * 3 for _ in range(9)] for _ in range(3)]
        for m in monologues:
            if m == skip_m:
                continue
            for o in objects:
                if o == skip_o:
                    continue
                for t in range(2, length[m] + 1):
                    joint = _joint(p_l, p_c, (m, t, o))
                    for before in heard.get((m, t - 1), []):
                        for after in heard.get((m, t), []):
                            for j in range(9):
                                counts[STATUSES.index(before[o])][j][STATUSES.index(after[o])] += (
                                    joint[j]
                                )
        table = [[[1 / 3] * 3 for _ in range(9)] for _ in range(3)]
        for a in range(3):
            for j in range(9):
                total = sum(counts[a][j]) + 3 * alpha
                if total > 0:
                    table[a][j] = [(c + alpha) / total for c in counts[a][j]]
        return counts, table

    fsm = fsm_mm_naive()
    predictions = []
    for m in monologues:
        for o in objects:
            _, table = train(m, o)
            observations = [_joint(p_l, p_c, (m, t, o)) for t in range(1, length[m] + 1)]
            runs = {
                "csf_mm_uniform": _run(table, [1 / 3, 1 / 3, 1 / 3], observations),
                "csf_mm_informed": _run(table, [0.05, 0.10, 0.85], observations),
                "fsm_mm": _run(fsm, [0.0, 0.0, 1.0], observations),
            }
            for t in range(1, length[m] + 1):
                if not heard.get((m, t)):
                    continue
                predictions.append(
                    {
                        "monologue": m,
                        "object": o,
                        "utterance": t,
                        "cues": p_c[(m, t, o)],
                        "beliefs": {name: run[t - 1] for name, run in runs.items()},
                    }
                )
    counts, table = train(None, None)
    return {"counts_mm": counts, "table_mm": table, "predictions": predictions}


def ml_mm_sequences(linguistic, responses, cues) -> dict:
    """Return {(m, o): [(9-symbol observation, counts)] up to its last step with a participant}."""
    p_l, p_c, length, monologues, objects, heard = _study(linguistic, responses, cues)
    out = {}
    for m in monologues:
        for o in objects:
            steps = []
            for t in range(1, length[m] + 1):
                counts = [0, 0, 0]
                for codes in heard.get((m, t), []):
                    counts[STATUSES.index(codes[o])] += 1
                steps.append((_joint(p_l, p_c, (m, t, o)), counts))
            while steps and sum(steps[-1][1]) == 0:
                steps.pop()
            out[(m, o)] = steps or None
    return out


def ml_mm_log_likelihood_naive(table, prior, sequences) -> float:
    """Return step 16's data term over 9-symbol sequences (lists of (observation, counts))."""
    total = 0.0
    for steps in sequences:
        belief = list(prior)
        for p, counts in steps:
            belief = [
                sum(belief[a] * p[j] * table[a][j][s] for a in range(3) for j in range(9))
                for s in range(3)
            ]
            for s in range(3):
                if counts[s] > 0:
                    total += counts[s] * (math.log(belief[s]) if belief[s] > 0 else -math.inf)
    return total


def fit_ml_mm_naive(sequences):
    """Return (table, prior, log-likelihood) maximising step 16 over 9 symbols, from uniform."""
    present = [any(p[j] > 0 for steps in sequences for p, _ in steps) for j in range(9)]
    rows = [(a, j) for a in range(3) for j in range(9) if present[j]]

    def softmax(x):
        top = max(x)
        e = [math.exp(v - top) for v in x]
        return [v / sum(e) for v in e]

    def unpack(x):
        table = [[[1 / 3] * 3 for _ in range(9)] for _ in range(3)]
        for k, (a, j) in enumerate(rows):
            table[a][j] = softmax(list(x[3 * k : 3 * k + 3]))
        return table, softmax(list(x[3 * len(rows) :]))

    def negative(x):
        table, prior = unpack(x)
        return -ml_mm_log_likelihood_naive(table, prior, sequences)

    result = minimize(
        negative,
        np.zeros(3 * len(rows) + 3),
        method="L-BFGS-B",
        options={"ftol": 1e-13, "gtol": 1e-9, "maxiter": 20_000, "maxfun": 200_000},
    )
    table, prior = unpack(result.x)
    return table, prior, -float(result.fun)
