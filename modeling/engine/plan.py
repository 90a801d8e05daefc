"""Study planning: the power of the exact McNemar test between two models, by simulation."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from .comparison import compare, holm
from .counts import leave_one_out_counts, sequence_counts, transition_counts
from .evaluation import MODELS, predict_study
from .filter import (
    INFORMED_PRIOR,
    UNIFORM_PRIOR,
    check_distribution,
    filter_beliefs,
    table_from_counts,
)
from .fsm import FSM_PRIOR, fsm_table
from .inputs import LinguisticTable, parse_cues, parse_inputs
from .metrics import accuracies
from .ml import MaximumLikelihoodFilter
from .multimodal import MULTIMODAL_MODELS
from .ratings import SCALE, signed_rank
from .results import EvaluationResult
from .simulate import _answers, cell_probabilities, simulate_study
from .statuses import argmax_first
from .study import StudyArrays, study_arrays

SCHEMA = "givenness.plan/1"
DEFAULT_GRID = (2, 4, 6, 8, 12, 16, 24, 32)
DEFAULT_PAIR = ("csf_uniform", "fsm")
DEFAULT_REPLICATES = 200
DEFAULT_SIGNIFICANCE = 0.05
DEFAULT_POWER = 0.8
CROWD_MODELS = ("shares", "filter")
# The models lean_predictions runs; the others go through the evaluation's predict_study.
LEAN_MODELS = ("csf_uniform", "csf_informed", "fsm", "random", "always_f")
MAX_PARTICIPANTS_PER_CELL = 10_000

Progress = Callable[[int, int, str], None]


@dataclass(frozen=True)
class PlanDesign:
    """The shape of the study to plan and the crowd that answers it.

    ``cell_probabilities[m, t, o]`` is the chance that a participant who heard prefix t+1 of
    monologue m is coded (I, A, F) for object o; ``p_l`` the linguistic statuses, zero-padded,
    and ``p_c`` the cues (protocol step 22) where the design has them (the multimodal models
    need them).
    """

    monologues: tuple[str, ...]
    objects: tuple[str, ...]
    lengths: np.ndarray
    p_l: np.ndarray
    cell_probabilities: np.ndarray
    exclusion_rate: float
    source: str
    crowd: str
    smoothing: float = 0.0
    fsm: str = "W"
    ml_alpha: float = 0.0
    repeat_monologues: int = 1
    p_c: np.ndarray | None = None

    @property
    def n_cells(self) -> int:
        """Return the number of monologue x prefix cells participants are spread over."""
        return int(self.lengths.sum())

    def repeated(self, times: int) -> PlanDesign:
        """Return the design with every monologue used ``times`` times (fresh participants each)."""
        if isinstance(times, bool) or not isinstance(times, int) or times < 1:
            raise ValueError(f"repeat_monologues must be a whole number ≥ 1, not {times!r}")
        if times == 1:
            return self
        names = tuple(f"{m}~{k}" if k else m for k in range(times) for m in self.monologues)
        return replace(
            self,
            monologues=names,
            lengths=np.tile(self.lengths, times),
            p_l=np.tile(self.p_l, (times, 1, 1, 1)),
            cell_probabilities=np.tile(self.cell_probabilities, (times, 1, 1, 1)),
            repeat_monologues=self.repeat_monologues * times,
            p_c=None if self.p_c is None else np.tile(self.p_c, (times, 1, 1, 1)),
        )

    def summary(self) -> dict:
        """Return the design's shape and crowd model as a JSON-safe dict."""
        out = {
            "source": self.source,
            "crowd": self.crowd,
            "monologues": len(self.monologues),
            "lengths": [int(t) for t in self.lengths],
            "objects": len(self.objects),
            "cells": self.n_cells,
            "exclusion_rate": float(self.exclusion_rate),
            "smoothing": float(self.smoothing),
            "fsm": self.fsm,
            "ml_alpha": float(self.ml_alpha),
            "repeat_monologues": int(self.repeat_monologues),
        }
        if self.p_c is not None:
            out["cues"] = True
        return out


def _filter_probabilities(
    p_l: np.ndarray, lengths: np.ndarray, table: np.ndarray, prior: np.ndarray, noise: float
) -> np.ndarray:
    linguistic = LinguisticTable(monologues=(), objects=(), lengths=lengths, p_l=p_l)
    return cell_probabilities(linguistic, table, prior, noise)


def _check_crowd(crowd: str, noise: float) -> None:
    if crowd not in CROWD_MODELS:
        raise ValueError(f"crowd must be one of {', '.join(CROWD_MODELS)}, not {crowd!r}")
    if not 0 <= noise <= 1:
        raise ValueError(f"noise must be in [0, 1], not {noise!r}")


def _pilot_design(
    *,
    monologues: Sequence[str],
    objects: Sequence[str],
    lengths: np.ndarray,
    p_l: np.ndarray,
    histograms: np.ndarray,
    table: np.ndarray,
    prior: np.ndarray,
    n_participants: int,
    n_excluded: int,
    crowd: str,
    noise: float,
    smoothing: float,
    fsm: str,
    ml_alpha: float = 0.0,
) -> PlanDesign:
    """Return a pilot's design: its cells' answer shares, or its filter, as the crowd."""
    fitted = _filter_probabilities(p_l, lengths, table, prior, noise)
    if crowd == "shares":
        size = histograms.sum(axis=-1, keepdims=True)
        # A cell nobody answered in the pilot falls back to the pilot's filter.
        probabilities = np.where(size > 0, histograms / np.maximum(size, 1), fitted)
    else:
        probabilities = fitted
    total = n_participants + n_excluded
    return PlanDesign(
        monologues=tuple(monologues),
        objects=tuple(objects),
        lengths=np.asarray(lengths, dtype=np.int64),
        p_l=np.asarray(p_l, dtype=float),
        cell_probabilities=probabilities,
        exclusion_rate=n_excluded / total if total else 0.0,
        source="pilot",
        crowd=crowd,
        smoothing=float(smoothing),
        fsm=fsm,
        ml_alpha=float(ml_alpha),
    )


def design_from_study(
    study: StudyArrays,
    *,
    crowd: str = "shares",
    noise: float = 0.1,
    smoothing: float = 0.0,
    fsm: str = "W",
    ml_alpha: float = 0.0,
) -> PlanDesign:
    """Return the design of a pilot given as study arrays.

    The ``filter`` crowd is csf_ml's fit to the pilot (protocol step 16, with ``ml_alpha``):
    the table and prior under which the pilot's answers are most likely.
    """
    _check_crowd(crowd, noise)
    fsm_table(fsm)
    histograms = study.histograms.astype(float)
    if crowd == "filter":
        fit = MaximumLikelihoodFilter(ml_alpha).fit(histograms, study.p_l, study.lengths)
        table, prior = fit.table_, fit.prior_
    else:  # only a pilot's unanswered cells use it
        table = table_from_counts(transition_counts(histograms, study.p_l))
        prior = np.asarray(INFORMED_PRIOR)
    return _pilot_design(
        monologues=study.monologues,
        objects=study.objects,
        lengths=study.lengths,
        p_l=study.p_l,
        histograms=histograms,
        table=table,
        prior=prior,
        n_participants=study.n_participants,
        n_excluded=study.n_excluded,
        crowd=crowd,
        noise=noise,
        smoothing=smoothing,
        fsm=fsm,
        ml_alpha=ml_alpha,
    )


def design_from_inputs(
    linguistic: pd.DataFrame,
    responses: pd.DataFrame,
    *,
    crowd: str = "shares",
    noise: float = 0.1,
    smoothing: float = 0.0,
    fsm: str = "W",
    ml_alpha: float = 0.0,
    linguistic_source: str = "linguistic.csv",
    responses_source: str = "responses.csv",
) -> PlanDesign:
    """Return the design of a pilot given as the engine's two input tables.

    Raises
    ------
    InputError
        If either table is invalid.
    """
    table, parsed = parse_inputs(
        linguistic,
        responses,
        linguistic_source=linguistic_source,
        responses_source=responses_source,
    )
    return design_from_study(
        study_arrays(table, parsed),
        crowd=crowd,
        noise=noise,
        smoothing=smoothing,
        fsm=fsm,
        ml_alpha=ml_alpha,
    )


def design_from_evaluation(
    evaluation: EvaluationResult | Mapping, *, crowd: str = "shares", noise: float = 0.1
) -> PlanDesign:
    """Return the design of a pilot given as its evaluation (or the content of its JSON file).

    The shape comes from ``monologues`` and ``objects``, the linguistic statuses and the crowd's
    answers from ``predictions``; ``filter`` uses ``table_ml`` and ``prior_ml`` where the
    evaluation has them (the fit to the crowd's own answers), else ``table`` and the informed
    prior. The smoothing and FSM variant are the pilot's own.

    Raises
    ------
    ValueError
        If a key is missing or a (monologue, utterance, object) has no prediction.
    """
    _check_crowd(crowd, noise)
    if not isinstance(evaluation, EvaluationResult):
        try:
            evaluation = EvaluationResult.from_dict(evaluation)
        except (KeyError, TypeError, ValueError, AttributeError) as error:
            raise ValueError(f"not an evaluation.json: missing or malformed {error}") from None
    options = evaluation.options
    table = np.asarray(
        evaluation.table if evaluation.table_ml is None else evaluation.table_ml, dtype=float
    ).reshape(3, 3, 3)
    prior = check_distribution(
        INFORMED_PRIOR if evaluation.prior_ml is None else evaluation.prior_ml, "prior"
    )
    monologues = sorted(evaluation.monologues)
    objects = list(evaluation.objects)
    lengths = np.asarray([int(evaluation.monologues[m]) for m in monologues], dtype=np.int64)
    m_index = {m: k for k, m in enumerate(monologues)}
    o_index = {o: k for k, o in enumerate(objects)}
    shape = (len(monologues), int(lengths.max(initial=0)), len(objects), 3)
    p_l = np.zeros(shape)
    histograms = np.zeros(shape)
    seen = np.zeros(shape[:3], dtype=bool)
    try:
        for row in evaluation.predictions:
            key = (m_index[row.monologue], row.utterance - 1, o_index[row.object])
            p_l[key] = row.linguistic
            histograms[key] = row.crowd
            seen[key] = True
    except (KeyError, TypeError, ValueError, IndexError) as error:
        raise ValueError(f"a prediction of the evaluation is malformed: {error}") from None
    valid = np.arange(shape[1])[None, :, None] < lengths[:, None, None]
    missing = np.argwhere(valid & ~seen)
    if len(missing):
        m, t, o = missing[0]
        raise ValueError(
            f"{len(missing)} (monologue, utterance, object) cells have no prediction, the first "
            f"({monologues[m]}, {t + 1}, {objects[o]}): the pilot needs a participant for every "
            "prefix"
        )
    return _pilot_design(
        monologues=monologues,
        objects=objects,
        lengths=lengths,
        p_l=p_l,
        histograms=histograms,
        table=table,
        prior=prior,
        n_participants=int(evaluation.n_participants),
        n_excluded=int(evaluation.n_excluded),
        crowd=crowd,
        noise=noise,
        smoothing=float(options.alpha),
        fsm=str(options.fsm),
        ml_alpha=float(options.ml_alpha or 0.0),
    )


def design_from_simulator(
    *,
    n_monologues: int = 4,
    n_utterances: int | Sequence[int] = 4,
    n_objects: int = 8,
    table: np.ndarray | None = None,
    prior: Sequence[float] = INFORMED_PRIOR,
    noise: float = 0.1,
    seed: int = 0,
    attention_fail_rate: float = 0.0125,
    cues: bool = False,
    cue_strength: float = 0.0,
) -> PlanDesign:
    """Return the simulator's design: its annotations and its generating table as the crowd.

    The defaults are the paper's shape (4 monologues of 4 utterances, 8 objects) and the
    simulator's GH-plausible table (``simulate.DEFAULT_TABLE``). With ``cues`` the simulator
    draws gaze and gestures and the crowd reacts to them with ``cue_strength`` (0 to 1), so
    that the multimodal models (e.g. ``csf_mm_ml`` against ``csf_ml``) can be planned.
    """
    study = simulate_study(
        n_monologues=n_monologues,
        n_utterances=n_utterances,
        n_objects=n_objects,
        n_participants=1,
        table=table,
        prior=prior,
        noise=noise,
        seed=seed,
        cues=cues,
        cue_strength=cue_strength,
    )
    linguistic_arrays, _ = parse_inputs(study.linguistic, study.responses)
    p_c = None if study.cues is None else parse_cues(study.cues, linguistic_arrays)[0]
    return PlanDesign(
        monologues=linguistic_arrays.monologues,
        objects=linguistic_arrays.objects,
        lengths=linguistic_arrays.lengths,
        p_l=linguistic_arrays.p_l,
        cell_probabilities=study.cell_probabilities,
        exclusion_rate=float(attention_fail_rate),
        source="simulator",
        crowd="filter",
        p_c=p_c,
    )


@dataclass(frozen=True)
class PowerPoint:
    """The power at one number of participants per cell, with its 95% Clopper-Pearson interval.

    ``a_better`` counts the rejections in which model a was the more accurate one.
    """

    participants_per_cell: int
    participants: int
    replicates: int
    rejections: int
    a_better: int
    power: float
    ci95: tuple[float, float]
    mean_accuracy_a: float
    mean_accuracy_b: float
    mean_predictions: float

    def to_dict(self) -> dict:
        """Return a JSON-safe dict."""
        return {
            "participants_per_cell": self.participants_per_cell,
            "participants": self.participants,
            "replicates": self.replicates,
            "rejections": self.rejections,
            "a_better": self.a_better,
            "power": self.power,
            "ci95": list(self.ci95),
            "mean_accuracy_a": self.mean_accuracy_a,
            "mean_accuracy_b": self.mean_accuracy_b,
            "mean_predictions": self.mean_predictions,
        }

    @classmethod
    def from_dict(cls, data: Mapping) -> PowerPoint:
        """Return the point a ``to_dict`` gave."""
        return cls(**{**data, "ci95": tuple(data["ci95"])})


@dataclass(frozen=True)
class PowerPlan:
    """A power curve of the exact McNemar test between models a and b, and what it answers."""

    pair: tuple[str, str]
    significance: float
    target_power: float
    seed: int
    replicates: int
    design: dict
    points: tuple[PowerPoint, ...]
    answer_participants_per_cell: int | None
    answer: str
    schema: str = field(default=SCHEMA)

    def to_dict(self) -> dict:
        """Return a JSON-safe dict (``plan.json``)."""
        return {
            "schema": self.schema,
            "pair": list(self.pair),
            "significance": self.significance,
            "target_power": self.target_power,
            "seed": self.seed,
            "replicates": self.replicates,
            "design": dict(self.design),
            "points": [p.to_dict() for p in self.points],
            "answer_participants_per_cell": self.answer_participants_per_cell,
            "answer": self.answer,
        }

    @classmethod
    def from_dict(cls, data: Mapping) -> PowerPlan:
        """Return the plan a ``to_dict`` gave."""
        if data.get("schema") != SCHEMA:
            raise ValueError(f"not a {SCHEMA} document")
        return cls(
            pair=tuple(data["pair"]),
            significance=float(data["significance"]),
            target_power=float(data["target_power"]),
            seed=int(data["seed"]),
            replicates=int(data["replicates"]),
            design=dict(data["design"]),
            points=tuple(PowerPoint.from_dict(p) for p in data["points"]),
            answer_participants_per_cell=data["answer_participants_per_cell"],
            answer=str(data["answer"]),
        )

    def curve_frame(self) -> pd.DataFrame:
        """Return the power curve as a table (``power.csv``)."""
        return pd.DataFrame(
            [
                {
                    "participants_per_cell": p.participants_per_cell,
                    "participants": p.participants,
                    "replicates": p.replicates,
                    "rejections": p.rejections,
                    "power": p.power,
                    "ci95_low": p.ci95[0],
                    "ci95_high": p.ci95[1],
                    "a_better": p.a_better,
                    "mean_accuracy_a": p.mean_accuracy_a,
                    "mean_accuracy_b": p.mean_accuracy_b,
                }
                for p in self.points
            ]
        )


def check_plan_parameters(
    *,
    grid: Sequence[int],
    replicates: int,
    pair: Sequence[str],
    significance: float,
    power: float,
    seed: int,
) -> list[str]:
    """Return one line per bad planning parameter (empty when all are good)."""
    problems = []
    grid = list(grid)
    whole = all(isinstance(n, int | np.integer) and not isinstance(n, bool) for n in grid)
    if not grid or not whole or min(grid) < 1 or max(grid) > MAX_PARTICIPANTS_PER_CELL:
        problems.append(
            f"grid must be whole numbers of participants per cell from 1 to "
            f"{MAX_PARTICIPANTS_PER_CELL}, not {grid!r}"
        )
    elif sorted(set(grid)) != grid:
        problems.append(f"grid must be increasing without repeats, not {grid!r}")
    if isinstance(replicates, bool) or not isinstance(replicates, int) or replicates < 1:
        problems.append(f"replicates must be a whole number ≥ 1, not {replicates!r}")
    pair = list(pair)
    known = (*MODELS, *MULTIMODAL_MODELS)
    if len(pair) != 2 or any(m not in known for m in pair) or pair[0] == pair[1]:
        problems.append(f"pair must be two different models of {', '.join(known)}, not {pair!r}")
    for name, value in (("significance", significance), ("power", power)):
        if not isinstance(value, int | float) or not 0 < value < 1:
            problems.append(f"{name} must be a number strictly between 0 and 1, not {value!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        problems.append(f"seed must be a whole number ≥ 0, not {seed!r}")
    return problems


def _simulated_study(design: PlanDesign, n: int, rng: np.random.Generator) -> StudyArrays:
    """Draw n participants per cell of the design and return their coded histograms."""
    n_monologues, t_max, n_objects, _ = design.cell_probabilities.shape
    cells = np.flatnonzero((np.arange(t_max)[None, :] < design.lengths[:, None]).ravel())
    included = rng.random(len(cells) * n) >= design.exclusion_rate
    cell = np.repeat(cells, n)[included]
    flat = design.cell_probabilities.reshape(n_monologues * t_max, n_objects, 3)
    q1, q2 = _answers(flat, cell, rng)
    # Protocol step 2: I if Q1 is the object, else A if it is in Q2, else F.
    status = np.where(q1[:, None] == np.arange(n_objects)[None, :], 0, np.where(q2, 1, 2))
    index = (cell[:, None] * n_objects + np.arange(n_objects)[None, :]) * 3 + status
    histograms = np.bincount(index.ravel(), minlength=n_monologues * t_max * n_objects * 3)
    return StudyArrays(
        monologues=design.monologues,
        objects=design.objects,
        lengths=design.lengths,
        p_l=design.p_l,
        histograms=histograms.reshape(n_monologues, t_max, n_objects, 3),
        n_participants=int(included.sum()),
        n_excluded=int((~included).sum()),
        n_dropped=0,
        p_c=design.p_c,
    )


PRIORS = {"csf_uniform": UNIFORM_PRIOR, "csf_informed": INFORMED_PRIOR}


def lean_predictions(
    study: StudyArrays, models: Sequence[str], *, seed: int, smoothing: float, fsm: str
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Return the truth and the given paper models' predictions, as ``predict_study`` makes them.

    Protocol steps 4-10 for the models asked for only, without the fits and scores a plan does
    not use (a test checks that it equals ``predict_study``).
    """
    n_monologues, t_max, n_objects, _ = study.p_l.shape
    sequences = study.p_l.transpose(0, 2, 1, 3).reshape(n_monologues * n_objects, t_max, 3)
    counts = study.histograms.transpose(0, 2, 1, 3).reshape(n_monologues * n_objects, t_max, 3)
    step = np.arange(t_max)[None, :]
    length = np.repeat(study.lengths, n_objects)[:, None]
    seq_index, t_index = np.nonzero((counts.sum(axis=-1) > 0) & (step < length))
    truth = argmax_first(counts[seq_index, t_index])
    predicted = {}
    if any(m in PRIORS for m in models):
        per_sequence = sequence_counts(study.histograms.astype(float), study.p_l)
        tables = table_from_counts(leave_one_out_counts(per_sequence), smoothing)
        tables = tables.reshape(n_monologues * n_objects, 3, 3, 3)
        for model in (m for m in models if m in PRIORS):
            beliefs = filter_beliefs(tables, sequences, np.asarray(PRIORS[model]))
            predicted[model] = argmax_first(beliefs[seq_index, t_index])
    if "fsm" in models:
        beliefs = filter_beliefs(fsm_table(fsm), sequences, np.asarray(FSM_PRIOR))
        predicted["fsm"] = argmax_first(beliefs[seq_index, t_index])
    if "random" in models:
        predicted["random"] = np.random.default_rng(seed).integers(0, 3, size=len(truth))
    if "always_f" in models:
        predicted["always_f"] = np.full(len(truth), 2)
    return truth, predicted


def _pair_hits(
    study: StudyArrays, pair: tuple[str, str], seed: int, design: PlanDesign
) -> tuple[np.ndarray, np.ndarray]:
    """Return the hits of both models of the pair by the protocol's leave-one-out predictions."""
    if all(m in LEAN_MODELS for m in pair):
        truth, predicted = lean_predictions(
            study, pair, seed=seed, smoothing=design.smoothing, fsm=design.fsm
        )
    else:  # csf_ml, the multimodal models: their leave-one-out fits, as the evaluation's
        predictions, _ = predict_study(
            study, seed=seed, alpha=design.smoothing, fsm=design.fsm, ml_alpha=design.ml_alpha
        )
        truth, predicted = predictions.truth, predictions.predicted
    a, b = (predicted[m] == truth for m in pair)
    return a, b


def plan_power(
    design: PlanDesign,
    *,
    grid: Sequence[int] = DEFAULT_GRID,
    replicates: int = DEFAULT_REPLICATES,
    pair: Sequence[str] = DEFAULT_PAIR,
    significance: float = DEFAULT_SIGNIFICANCE,
    power: float = DEFAULT_POWER,
    seed: int = 0,
    progress: Progress | None = None,
) -> PowerPlan:
    """Simulate studies of the design at each grid size and return the McNemar test's power.

    Each replicate draws ``n`` participants for every monologue x prefix cell (each excluded
    with the design's exclusion rate), codes them (protocol step 2), predicts by the protocol's
    leave-one-out (steps 4-10) and tests the pair with the exact two-sided McNemar p (step 12,
    not Holm-adjusted); the power is the share of replicates with ``p_exact <= significance``.
    Replicate r draws from ``SeedSequence(seed, spawn_key=(r,))`` at every grid size: the sizes
    share random numbers, which keeps the curve smooth, and adding grid points or replicates
    changes no earlier one.

    Raises
    ------
    ValueError
        If a parameter is out of range (one line per problem).
    """
    grid = [int(n) if isinstance(n, np.integer) else n for n in grid]
    problems = check_plan_parameters(
        grid=grid,
        replicates=replicates,
        pair=pair,
        significance=significance,
        power=power,
        seed=seed,
    )
    if problems:
        raise ValueError("\n".join(problems))
    if design.p_c is None and any(m in MULTIMODAL_MODELS for m in pair):
        raise ValueError(f"{' and '.join(pair)}: the multimodal models need a design with cues")
    pair = (pair[0], pair[1])
    total = len(grid) * replicates
    points = []
    for g, n in enumerate(grid):
        rejections = a_better = 0
        accuracy_a = accuracy_b = predictions = 0.0
        for r in range(replicates):
            rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(r,)))
            study = _simulated_study(design, n, rng)
            hits_a, hits_b = _pair_hits(study, pair, int(rng.integers(2**32)), design)
            comparison = compare(hits_a, hits_b, a=pair[0], b=pair[1])
            if comparison.p_exact <= significance:
                rejections += 1
                a_better += int(comparison.n_sf > comparison.n_fs)
            size = max(len(hits_a), 1)
            accuracy_a += float(hits_a.sum()) / size
            accuracy_b += float(hits_b.sum()) / size
            predictions += len(hits_a)
            if progress is not None:
                progress(g * replicates + r + 1, total, f"{n} per cell")
        (interval,) = accuracies(np.array([rejections]), np.array([replicates]))
        points.append(
            PowerPoint(
                participants_per_cell=n,
                participants=n * design.n_cells,
                replicates=replicates,
                rejections=rejections,
                a_better=a_better,
                power=rejections / replicates,
                ci95=interval.ci95,
                mean_accuracy_a=float(accuracy_a / replicates),
                mean_accuracy_b=float(accuracy_b / replicates),
                mean_predictions=float(predictions / replicates),
            )
        )
    reached = next((p for p in points if p.power >= power), None)
    return PowerPlan(
        pair=pair,
        significance=float(significance),
        target_power=float(power),
        seed=int(seed),
        replicates=int(replicates),
        design=design.summary(),
        points=tuple(points),
        answer_participants_per_cell=None if reached is None else reached.participants_per_cell,
        answer=answer_text(points, pair, power, significance, design.n_cells),
    )


def answer_text(
    points: Sequence[PowerPoint],
    pair: Sequence[str],
    power: float,
    significance: float,
    n_cells: int,
) -> str:
    """Return the plan's one-line answer: the smallest grid size reaching the target power."""
    test = f"the exact McNemar test of {pair[0]} vs {pair[1]} at alpha = {significance:g}"
    reached = next((p for p in points if p.power >= power), None)
    if reached is not None:
        n = reached.participants_per_cell
        low, high = reached.ci95
        return (
            f"About {n} participants per cell ({n * n_cells} in all) for {_percent(power)} power "
            f"of {test} (estimated power {reached.power:.2f}, 95% MC interval {low:.2f}-{high:.2f})."
        )
    n = points[-1].participants_per_cell
    return (
        f"Not reached within {n} per cell: power {points[-1].power:.2f} at {n}, "
        f"below the {_percent(power)} asked of {test}."
    )


def _percent(value: float) -> str:
    text = f"{100 * value:.1f}".rstrip("0").rstrip(".")
    return f"{text} %"


# The rating comparison (survey's naturalness item): ratings simulated from a pilot.
RATING_DEFAULT_GRID = (3, 6, 9, 12, 18, 24, 36)


@dataclass(frozen=True)
class RatingPowerPoint:
    """The power of every pair of sources at one number of participants per cell."""

    participants_per_cell: int
    participants: int
    replicates: int
    power: dict[str, float]


@dataclass(frozen=True)
class RatingPlan:
    """The power curve of the rating comparison and its one-line answer for the pair asked."""

    means: dict[str, float]
    sd: float
    cell_sd: float
    n_cells: int
    pair: tuple[str, str]
    significance: float
    target_power: float
    seed: int
    points: tuple[RatingPowerPoint, ...]
    answer_participants_per_cell: int | None
    answer: str

    def to_dict(self) -> dict:
        """Return a JSON-safe dict."""
        return {
            **{k: v for k, v in self.__dict__.items() if k != "points"},
            "pair": list(self.pair),
            "points": [p.__dict__ for p in self.points],
        }


def pair_name(a: str, b: str) -> str:
    """Return how a pair of sources is named in a rating plan: "a vs b"."""
    return f"{a} vs {b}"


def rating_plan_problems(
    *,
    means: Mapping[str, float],
    sd: float,
    cell_sd: float,
    n_cells: int,
    grid: Sequence[int],
    replicates: int,
    pair: Sequence[str],
    significance: float,
    power: float,
) -> list[str]:
    """Return what is wrong with the parameters of a rating plan (empty when they are valid)."""
    problems = []
    if len(means) < 2:
        problems.append("the pilot needs the mean rating of at least two sources")
    for source, mean in means.items():
        if not SCALE[0] <= mean <= SCALE[1]:
            problems.append(f"the mean rating of {source} must be within 1-7, not {mean}")
    if not 0 < sd <= 6:
        problems.append(f"the spread of the ratings must be above 0 and at most 6, not {sd}")
    if not 0 <= cell_sd <= 6:
        problems.append(f"the spread between cells must be 0 to 6, not {cell_sd}")
    if not 2 <= n_cells <= 1000:
        problems.append(f"the number of cells must be 2 to 1000, not {n_cells}")
    if not grid or any(not 1 <= n <= MAX_PARTICIPANTS_PER_CELL for n in grid):
        problems.append(f"participants per cell must be 1 to {MAX_PARTICIPANTS_PER_CELL}")
    if not 1 <= replicates <= 10_000:
        problems.append(f"replicates must be 1 to 10000, not {replicates}")
    if len(pair) != 2 or pair[0] == pair[1] or any(s not in means for s in pair):
        problems.append("the pair must be two different sources of the pilot")
    if not 0 < significance < 1:
        problems.append(f"the significance level must be between 0 and 1, not {significance}")
    if not 0 < power < 1:
        problems.append(f"the target power must be between 0 and 1, not {power}")
    return problems


def plan_rating_power(
    means: Mapping[str, float],
    *,
    sd: float,
    n_cells: int,
    cell_sd: float = 0.0,
    grid: Sequence[int] = RATING_DEFAULT_GRID,
    replicates: int = DEFAULT_REPLICATES,
    pair: Sequence[str] | None = None,
    significance: float = DEFAULT_SIGNIFICANCE,
    power: float = DEFAULT_POWER,
    seed: int = 0,
) -> RatingPlan:
    """Simulate rating studies from a pilot and return the power of the paired comparison.

    Each replicate draws, for every one of n_cells cells, a cell effect (normal, cell_sd) and
    n participants split over the sources as the survey assigns them (balanced, one source each):
    a rating is the source's pilot mean plus the cell effect plus normal noise (sd), rounded and
    kept within 1-7. The analysis is the report's (modeling.engine.ratings): the signed-rank
    test of every pair over the cells' mean ratings, Holm over the pairs; a pair's power is the
    share of replicates with its Holm-adjusted p <= significance. Replicate r draws from
    ``SeedSequence(seed, spawn_key=(r,))`` at every size, as plan_power does.
    """
    sources = list(means)
    pair = tuple(pair) if pair is not None else (sources[0], sources[1])
    problems = rating_plan_problems(
        means=means,
        sd=sd,
        cell_sd=cell_sd,
        n_cells=n_cells,
        grid=grid,
        replicates=replicates,
        pair=pair,
        significance=significance,
        power=power,
    )
    if problems:
        raise ValueError("\n".join(problems))
    k = len(sources)
    centre = np.array([means[s] for s in sources], dtype=float)
    pairs = [(i, j) for i in range(k) for j in range(i + 1, k)]
    names = [pair_name(sources[i], sources[j]) for i, j in pairs]
    points = []
    for n in grid:
        # Balanced as the survey balances: the first n % k sources get one rater more.
        raters = np.array([n // k + (s < n % k) for s in range(k)])
        rejections = np.zeros(len(pairs))
        for r in range(replicates):
            rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(r,)))
            cell_effect = rng.normal(0.0, cell_sd, size=(n_cells, 1)) if cell_sd else 0.0
            cell_mean = np.full((n_cells, k), np.nan)
            for s in range(k):
                if raters[s]:
                    latent = centre[s] + cell_effect + rng.normal(0.0, sd, (n_cells, raters[s]))
                    cell_mean[:, s] = np.clip(np.rint(latent), *SCALE).mean(axis=1)
            p = []
            for i, j in pairs:
                d = cell_mean[:, i] - cell_mean[:, j]
                d = d[~np.isnan(d)]
                p.append(signed_rank(d)[1] if np.any(d != 0) else 1.0)
            rejections += holm(p) <= significance
        points.append(
            RatingPowerPoint(
                participants_per_cell=int(n),
                participants=int(n) * n_cells,
                replicates=replicates,
                power={
                    name: float(x / replicates) for name, x in zip(names, rejections, strict=True)
                },
            )
        )
    asked = pair_name(*pair) if pair_name(*pair) in names else pair_name(pair[1], pair[0])
    reached = next((pt for pt in points if pt.power[asked] >= power), None)
    family = f"Holm over {len(pairs)} pairs, " if len(pairs) > 1 else ""
    test = f"the signed-rank test of {asked} ({family}alpha = {significance:g})"
    if reached is not None:
        answer = (
            f"About {reached.participants_per_cell} participants per cell "
            f"({reached.participants} in all) for {_percent(power)} power of {test} "
            f"(estimated power {reached.power[asked]:.2f})."
        )
    else:
        last = points[-1]
        answer = (
            f"Not reached within {last.participants_per_cell} per cell: power "
            f"{last.power[asked]:.2f} there, below the {_percent(power)} asked of {test}."
        )
    return RatingPlan(
        means={s: float(means[s]) for s in sources},
        sd=float(sd),
        cell_sd=float(cell_sd),
        n_cells=int(n_cells),
        pair=(pair[0], pair[1]),
        significance=float(significance),
        target_power=float(power),
        seed=int(seed),
        points=tuple(points),
        answer_participants_per_cell=None if reached is None else reached.participants_per_cell,
        answer=answer,
    )
