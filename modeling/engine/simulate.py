"""Synthetic studies (annotations and crowd answers) generated from a known CSF table."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .counts import transition_counts
from .cues import CUE_STATUSES, CueInterval, cue_distributions
from .filter import INFORMED_PRIOR, check_distribution, filter_beliefs, table_from_counts
from .inputs import InputError, LinguisticTable, parse_linguistic
from .linguistic import linguistic_from_mentions
from .multimodal import SYMBOLS, joint_observations

# A GH-plausible table: topic mentions focus, mentions activate, silence decays.
DEFAULT_TABLE = np.array(
    [
        # previous I: N, M, T
        [[0.30, 0.50, 0.20], [0.30, 0.60, 0.10], [0.85, 0.10, 0.05]],
        # previous A
        [[0.05, 0.35, 0.60], [0.15, 0.75, 0.10], [0.80, 0.15, 0.05]],
        # previous F
        [[0.02, 0.08, 0.90], [0.10, 0.80, 0.10], [0.75, 0.20, 0.05]],
    ]
)

# A table whose rows depend strongly on the previous status (up to 0.6 between rows of the same
# linguistic status): unmentioned focus decays to activated, activated to familiar, and a mention
# of a familiar object activates it only half the time. Non-topic objects are rarely in focus,
# so a cell's in-focus mass stays below 1 and Q1's one-object limit does not distort the crowd:
# what it reports is the filter's belief, the model csf_ml assumes (with noise = 0).
MEMORY_TABLE = np.array(
    [
        # previous I: N, M, T
        [[0.05, 0.65, 0.30], [0.15, 0.75, 0.10], [0.80, 0.15, 0.05]],
        # previous A
        [[0.02, 0.38, 0.60], [0.10, 0.80, 0.10], [0.75, 0.20, 0.05]],
        # previous F
        [[0.01, 0.09, 0.90], [0.05, 0.45, 0.50], [0.60, 0.30, 0.10]],
    ]
)


# What a crowd that reacts to cues reports after a gaze at or a gesture to an object that was not
# the topic (protocol step 23's symbols (N or M, gaze or gesture)): activated, sometimes in focus.
CUE_ROWS = {"gaze": (0.15, 0.75, 0.10), "gesture": (0.35, 0.60, 0.05)}
# Chance that the speaker looks at or points to an object during a step, and a step's duration.
GAZE_RATE, GESTURE_RATE = 0.2, 0.1
STEP_SECONDS = (1.5, 4.0)


def multimodal_table(table: np.ndarray, strength: float) -> np.ndarray:
    """Return the (3, 9, 3) table of a crowd reacting to cues with strength in [0, 1].

    A cue leaves a topic's rows as they are and moves the rows of N and M towards CUE_ROWS by
    ``strength``; 0 is a crowd that ignores cues (every cue's row is the table's).
    """
    if not 0 <= strength <= 1:
        raise ValueError("cue strength must be in [0, 1]")
    out = np.empty((3, len(SYMBOLS), 3))
    for j, (linguistic, cue) in enumerate(SYMBOLS):
        row = table[:, "NMT".index(linguistic)]
        if cue != "none" and linguistic != "T":
            row = (1 - strength) * row + strength * np.asarray(CUE_ROWS[cue])
        out[:, j] = row
    return out


@dataclass(frozen=True)
class SimulatedStudy:
    """A synthetic study and the truth it was generated from.

    Attributes
    ----------
    linguistic, responses : DataFrame
        The two engine input tables.
    mentions, utterances : DataFrame
        The annotations behind ``linguistic`` (see :func:`linguistic_from_mentions`).
    table, prior : ndarray
        The generating table and prior.
    cell_probabilities : ndarray (M, T_max, O, 3)
        The exact probability of each coded status in each (monologue, prefix, object) cell.
    expected_table : ndarray (3, 3, 3)
        What the protocol's training converges to with infinitely many participants.
    cues, cue_intervals : DataFrame or None
        With cues: the cues.csv frame (protocol step 22) and the annotators' intervals
        (monologue, annotator, object, kind, start, end) it was computed from.
    table_mm : ndarray (3, 9, 3) or None
        With cues: the table the crowd followed (see :func:`multimodal_table`).
    """

    linguistic: pd.DataFrame
    responses: pd.DataFrame
    mentions: pd.DataFrame
    utterances: pd.DataFrame
    table: np.ndarray
    prior: np.ndarray
    cell_probabilities: np.ndarray
    expected_table: np.ndarray
    cues: pd.DataFrame | None = None
    cue_intervals: pd.DataFrame | None = None
    table_mm: np.ndarray | None = None


def _ids(prefix: str, n: int) -> list[str]:
    width = len(str(n))
    return [f"{prefix}{i:0{width}d}" for i in range(1, n + 1)]


def _check_table(table: np.ndarray | None) -> np.ndarray:
    table = DEFAULT_TABLE if table is None else np.asarray(table, dtype=float)
    if table.shape != (3, 3, 3) or not np.allclose(table.sum(axis=-1), 1.0, atol=1e-6):
        raise ValueError("table must have shape (3, 3, 3) with rows summing to 1")
    return table


def cell_probabilities(
    linguistic: LinguisticTable,
    table: np.ndarray,
    prior: np.ndarray,
    noise: float,
    p_c: np.ndarray | None = None,
) -> np.ndarray:
    """Return the probability of each coded status per (monologue, prefix, object) cell.

    The crowd's status distribution after prefix t is the filter's belief under the generating
    table, mixed with ``noise`` of uniform answers. Q1 admits one object, so where the in-focus
    mass of a cell's objects exceeds 1 it is scaled down and the excess moves to activated.
    With cues ``p_c`` (shaped as p_l) the table is (3, 9, 3) over step 23's symbols.
    """
    n_monologues, t_max, n_objects, _ = linguistic.p_l.shape
    observed = linguistic.p_l if p_c is None else joint_observations(linguistic.p_l, p_c)
    sequences = observed.transpose(0, 2, 1, 3).reshape(-1, t_max, observed.shape[-1])
    beliefs = filter_beliefs(table, sequences, prior)
    beliefs = beliefs.reshape(n_monologues, n_objects, t_max, 3).transpose(0, 2, 1, 3)
    probs = (1 - noise) * beliefs + noise / 3
    focus_total = probs[..., 0].sum(axis=2, keepdims=True)
    scale = np.where(focus_total > 1, 1 / np.maximum(focus_total, 1e-300), 1.0)
    excess = probs[..., 0] * (1 - scale)
    probs[..., 0] -= excess
    probs[..., 1] += excess
    valid = np.arange(t_max)[None, :, None] < linguistic.lengths[:, None, None]
    return np.where(valid[..., None], probs, 0.0)


def _answers(
    probs: np.ndarray, cell: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Draw Q1 (object index, -1 for none) and Q2 membership (n, O) for participants in cells."""
    n_objects = probs.shape[1]
    focus = probs[..., 0]
    cumulative = np.cumsum(focus, axis=1)
    q1 = (rng.random(len(cell))[:, None] >= cumulative[cell]).sum(axis=1)
    q1 = np.where(q1 >= n_objects, -1, q1)
    # Given Q1 is not o, o is in Q2 with P(A) / (1 - P(I)), which makes P(coded A) = P(A).
    free = 1 - focus
    conditional = np.divide(probs[..., 1], free, out=np.zeros_like(free), where=free > 1e-12)
    q2 = rng.random((len(cell), n_objects)) < conditional[cell]
    chosen = q1 >= 0
    # An object that is "it" is also a referent of "that" (in focus entails activated).
    q2[np.flatnonzero(chosen), q1[chosen]] = True
    return q1, q2


def _join(q2: np.ndarray, objects: Sequence[str]) -> list[str]:
    """Return each row of a membership matrix as ";"-joined object ids."""
    names = np.asarray(objects, dtype=object)
    rows, cols = np.nonzero(q2)
    bounds = np.searchsorted(rows, np.arange(q2.shape[0] + 1))
    picked = names[cols].tolist()
    return [";".join(picked[bounds[i] : bounds[i + 1]]) for i in range(q2.shape[0])]


def simulate_responses(
    linguistic: pd.DataFrame,
    *,
    n_participants: int,
    table: np.ndarray | None = None,
    prior: Sequence[float] = INFORMED_PRIOR,
    noise: float = 0.1,
    seed: int | np.random.Generator = 0,
    attention_fail_rate: float = 0.0125,
) -> pd.DataFrame:
    """Return a simulated crowd (responses.csv frame) for a given linguistic table.

    Participants are spread evenly over the monologue x prefix cells (cell sizes differ by at
    most one); those failing the attention check answer at random.

    Parameters
    ----------
    linguistic : DataFrame
        A valid linguistic table.
    n_participants : int
    table : ndarray (3, 3, 3), optional
        The generating table; a GH-plausible default otherwise.
    prior : sequence of 3 floats
    noise : float
        Share of each cell's answers that are uniform over (I, A, F).
    seed : int or numpy.random.Generator
    attention_fail_rate : float
    """
    parsed, problems = parse_linguistic(linguistic)
    if parsed is None:
        raise InputError(problems)
    rng = np.random.default_rng(seed)
    probs = cell_probabilities(
        parsed, _check_table(table), check_distribution(prior, "prior"), noise
    )
    return _responses(parsed, probs, n_participants, attention_fail_rate, rng)


def _responses(
    parsed: LinguisticTable,
    probs: np.ndarray,
    n_participants: int,
    attention_fail_rate: float,
    rng: np.random.Generator,
) -> pd.DataFrame:
    n_monologues, t_max, n_objects, _ = probs.shape
    cells = np.asarray(
        [m * t_max + t for m in range(n_monologues) for t in range(parsed.lengths[m])]
    )
    cell = rng.permutation(cells[np.arange(n_participants) % len(cells)])
    flat = probs.reshape(n_monologues * t_max, n_objects, 3)
    q1, q2 = _answers(flat, cell, rng)
    failed = rng.random(n_participants) < attention_fail_rate
    if failed.any():
        k = int(failed.sum())
        q1[failed] = rng.integers(0, n_objects, size=k)
        q2[failed] = rng.random((k, n_objects)) < 0.3
    objects = np.asarray(parsed.objects, dtype=object)
    return pd.DataFrame(
        {
            "participant": _ids("p", n_participants),
            "monologue": np.asarray(parsed.monologues, dtype=object)[cell // t_max],
            "prefix": cell % t_max + 1,
            "q1": np.where(q1 >= 0, objects[np.maximum(q1, 0)], ""),
            "q2": _join(q2, parsed.objects),
            "attention_passed": ~failed,
        }
    )


def _annotations(
    lengths: list[int],
    monologues: list[str],
    objects: list[str],
    n_annotators: int,
    annotator_noise: float,
    mention_rate: float,
    rng: np.random.Generator,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Draw a true linguistic status per utterance x object and noisy annotators' mentions."""
    annotators = _ids("a", n_annotators)
    mention_rows, utterance_rows = [], []
    n_objects = len(objects)
    for monologue, length in zip(monologues, lengths, strict=True):
        topic = int(rng.integers(n_objects))
        for t in range(1, length + 1):
            # Topics persist half the time, as in instructions about one object at a time.
            if rng.random() >= 0.5:
                topic = int(rng.integers(n_objects))
            mentioned = set(np.flatnonzero(rng.random(n_objects) < mention_rate)) - {topic}
            for annotator in annotators:
                utterance_rows.append((monologue, t, annotator))
                for o in range(n_objects):
                    truth = "T" if o == topic else ("M" if o in mentioned else "N")
                    label = truth
                    if rng.random() < annotator_noise:
                        label = "NMT"[int(rng.integers(3))]
                    if label != "N":
                        mention_rows.append((monologue, t, annotator, [objects[o]], label == "T"))
    mentions = pd.DataFrame(
        mention_rows, columns=["monologue", "utterance", "annotator", "objects", "topic"]
    )
    utterances = pd.DataFrame(utterance_rows, columns=["monologue", "utterance", "annotator"])
    return mentions, utterances


def simulate_study(
    *,
    n_monologues: int = 4,
    n_utterances: int | Sequence[int] = 4,
    n_objects: int = 8,
    n_annotators: int = 3,
    n_participants: int = 158,
    table: np.ndarray | None = None,
    prior: Sequence[float] = INFORMED_PRIOR,
    noise: float = 0.1,
    seed: int = 0,
    annotator_noise: float = 0.1,
    mention_rate: float = 0.15,
    attention_fail_rate: float = 0.0125,
    cues: bool = False,
    cue_strength: float = 0.0,
    n_cue_annotators: int = 2,
) -> SimulatedStudy:
    """Simulate annotations and crowd answers from a known table, prior and noise.

    Parameters
    ----------
    n_monologues, n_objects, n_annotators, n_participants : int
    n_utterances : int or sequence of int
        Utterances per monologue (one value for all, or one per monologue).
    table : ndarray (3, 3, 3), optional
        The generating table (a GH-plausible default otherwise).
    prior : sequence of 3 floats
    noise : float
        Share of uniform crowd answers.
    seed : int
    annotator_noise : float
        Chance that an annotator gives a random category for an utterance x object.
    mention_rate : float
        Chance that a non-topic object is mentioned in an utterance.
    attention_fail_rate : float
    cues : bool
        Draw the speaker's gaze and gestures (intervals on a time line of steps) and the cue
        annotators' intervals, and let the crowd react to the true cues.
    cue_strength : float
        How strongly the crowd reacts to cues, 0 (ignores them) to 1 (see multimodal_table).
    n_cue_annotators : int
        Annotators who mark the cues (each misses a cue or marks a spurious one with chance
        ``annotator_noise``).

    Returns
    -------
    SimulatedStudy
    """
    rng = np.random.default_rng(seed)
    lengths = (
        [int(n_utterances)] * n_monologues
        if np.isscalar(n_utterances)
        else [int(t) for t in n_utterances]
    )
    if len(lengths) != n_monologues or min(lengths) < 1:
        raise ValueError("n_utterances must be a positive int or one per monologue")
    monologues, objects = _ids("m", n_monologues), _ids("o", n_objects)
    mentions, utterances = _annotations(
        lengths, monologues, objects, n_annotators, annotator_noise, mention_rate, rng
    )
    linguistic = linguistic_from_mentions(mentions, utterances, objects)
    parsed, problems = parse_linguistic(linguistic)
    if parsed is None:
        raise InputError(problems)
    table = _check_table(table)
    prior = check_distribution(prior, "prior")
    drawn = None
    table_mm = None
    if cues:
        # A stream of its own, so that a study without cues draws exactly what it always did.
        drawn = _cues(parsed, n_cue_annotators, annotator_noise, np.random.default_rng([seed, 22]))
        table_mm = multimodal_table(table, cue_strength)
        probs = cell_probabilities(parsed, table_mm, prior, noise, p_c=drawn[2])
    else:
        probs = cell_probabilities(parsed, table, prior, noise)
    responses = _responses(parsed, probs, n_participants, attention_fail_rate, rng)
    return SimulatedStudy(
        linguistic=linguistic,
        responses=responses,
        mentions=mentions,
        utterances=utterances,
        table=table,
        prior=prior,
        cell_probabilities=probs,
        expected_table=expected_table(parsed, probs, responses),
        cues=None if drawn is None else drawn[0],
        cue_intervals=None if drawn is None else drawn[1],
        table_mm=table_mm,
    )


def _cues(
    parsed: LinguisticTable, n_annotators: int, annotator_noise: float, rng: np.random.Generator
) -> tuple[pd.DataFrame, pd.DataFrame, np.ndarray]:
    """Draw the speaker's cues and the annotators' intervals; return cues.csv, intervals, true p_C.

    Steps last STEP_SECONDS; in each, the speaker looks at an object with chance GAZE_RATE or
    points to it with chance GESTURE_RATE, for 0.3 to 1.5 s from a moment inside the step (a
    cue may run into the next step). Step 22 turns intervals into cues, the true ones with the
    speaker as the only annotator.
    """
    n_monologues, t_max, n_objects, _ = parsed.p_l.shape
    annotators = _ids("c", n_annotators)
    p_c = np.zeros((n_monologues, t_max, n_objects, 3))
    rows, interval_rows = [], []
    for m, (monologue, length) in enumerate(zip(parsed.monologues, parsed.lengths, strict=True)):
        bounds = np.concatenate([[0.0], np.cumsum(rng.uniform(*STEP_SECONDS, size=length))])
        steps = list(zip(bounds[:-1].tolist(), bounds[1:].tolist(), strict=True))
        true, marked = [], []
        for start, end in steps:
            draw = rng.random(n_objects)
            kinds = np.where(draw < GESTURE_RATE, "gesture", "")
            kinds = np.where(
                (draw >= GESTURE_RATE) & (draw < GESTURE_RATE + GAZE_RATE), "gaze", kinds
            )
            for o in np.flatnonzero(kinds != ""):
                begin = float(rng.uniform(start, end))
                finish = min(begin + float(rng.uniform(0.3, 1.5)), float(bounds[-1]))
                if finish <= begin:
                    continue
                cue = (parsed.objects[o], str(kinds[o]), begin, finish)
                true.append(CueInterval("speaker", *cue))
                for annotator in annotators:
                    if rng.random() >= annotator_noise:
                        marked.append(CueInterval(annotator, *cue))
            for annotator in annotators:
                if rng.random() < annotator_noise:
                    o = int(rng.integers(n_objects))
                    kind = ("gaze", "gesture")[int(rng.integers(2))]
                    begin = float(rng.uniform(start, end))
                    marked.append(
                        CueInterval(
                            annotator, parsed.objects[o], kind, begin, min(begin + 0.5, end)
                        )
                    )
        truth = cue_distributions(true, annotators=["speaker"], objects=parsed.objects, steps=steps)
        seen = cue_distributions(marked, annotators=annotators, objects=parsed.objects, steps=steps)
        for (t, obj), p in truth.items():
            p_c[m, t - 1, parsed.objects.index(obj)] = p
        for (t, obj), p in sorted(seen.items()):
            rows.append((monologue, t, obj, *p))
        interval_rows += [
            (monologue, i.annotator, i.object, i.kind, i.start, i.end) for i in marked
        ]
    cues = pd.DataFrame(rows, columns=["monologue", "utterance", "object", *CUE_STATUSES])
    intervals = pd.DataFrame(
        interval_rows, columns=["monologue", "annotator", "object", "kind", "start", "end"]
    )
    return cues, intervals, p_c


def expected_table(
    parsed: LinguisticTable, probs: np.ndarray, responses: pd.DataFrame
) -> np.ndarray:
    """Return the table the protocol trains from the expected histograms of the actual cells.

    Step-4 counts are bilinear in histograms of *different* participants, so their expectation
    is the same formula applied to expected histograms (cell size x cell probabilities).
    """
    included = responses[responses["attention_passed"]]
    t_max = probs.shape[1]
    m_index = pd.Index(parsed.monologues, dtype=object).get_indexer(included["monologue"])
    cell = m_index * t_max + included["prefix"].to_numpy() - 1
    sizes = np.bincount(cell, minlength=probs.shape[0] * t_max).reshape(-1, t_max)
    expected = probs * sizes[:, :, None, None]
    return table_from_counts(transition_counts(expected, parsed.p_l))
