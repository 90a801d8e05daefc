"""The leave-one-(monologue, object)-out evaluation of docs/design.md's protocols 1 and 2."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from .bootstrap import sequence_bootstrap
from .comparison import compare_all
from .counts import leave_one_out_counts, sequence_counts
from .filter import INFORMED_PRIOR, UNIFORM_PRIOR, filter_beliefs, table_from_counts
from .form_models import referring_forms
from .fsm import FSM_PRIOR, fsm_table
from .inputs import FormsTable, InputError, parse_cues, parse_forms, parse_inputs
from .leave_one_out import leave_one_out_fits
from .metrics import (
    accuracies,
    accuracy,
    confusion_matrix,
    macro_f1,
    probabilistic_scores,
    status_scores,
)
from .ml import MaximumLikelihoodFilter, log_likelihood
from .multimodal import MultimodalFits, multimodal_fits
from .results import (
    EvaluationResult,
    Options,
    PredictionRow,
    ProbabilisticSummary,
    TrainedOn,
)
from .statuses import COGNITIVE_STATUSES, LINGUISTIC_STATUSES, argmax_first, check_q1_only
from .study import StudyArrays, study_arrays

PROTOCOL_VERSION = 2
# Protocol 3 is recorded only when one of its inputs (forms, cues) is used.
FORMS_PROTOCOL_VERSION = 3
PAPER_MODELS = ("csf_uniform", "csf_informed", "fsm", "random", "always_f")
MODELS = (*PAPER_MODELS, "csf_ml")
TRANSFER_MODELS = (*MODELS, "csf_uniform_loo", "csf_informed_loo", "csf_ml_loo")
DEFAULT_EPSILON = 0.01

Progress = Callable[[int, int, str], None]


@dataclass(frozen=True)
class TrainingSet:
    """A study to train on (protocol step 20): its two input tables, a name and a fingerprint.

    ``fingerprint`` identifies the data (the CLI uses the SHA-256 of the two files' bytes,
    ``linguistic_sha256`` and ``responses_sha256``; callers without files may leave them empty).
    """

    linguistic: pd.DataFrame
    responses: pd.DataFrame
    name: str
    fingerprint: str
    linguistic_sha256: str = ""
    responses_sha256: str = ""

    def record(self) -> TrainedOn:
        """Return the record of options.train."""
        return TrainedOn(
            name=self.name,
            fingerprint=self.fingerprint,
            linguistic_sha256=self.linguistic_sha256,
            responses_sha256=self.responses_sha256,
        )


@dataclass(frozen=True)
class Fits:
    """The tables trained on all the training data, and each estimator's log-likelihood there."""

    table: np.ndarray
    counts: np.ndarray
    table_ml: np.ndarray | None
    prior_ml: np.ndarray | None
    log_likelihood: dict[str, float | None]
    multimodal: MultimodalFits | None = None


@dataclass(frozen=True)
class Predictions:
    """Every evaluated (monologue, object, utterance), in protocol order, with each model's output.

    ``beliefs[model]`` is (n, 3) over (I, A, F) and ``predicted[model]`` (n,) indices into it.
    """

    monologue: np.ndarray
    object: np.ndarray
    utterance: np.ndarray
    sequence: np.ndarray
    truth: np.ndarray
    crowd_counts: np.ndarray
    p_l: np.ndarray
    beliefs: dict[str, np.ndarray]
    predicted: dict[str, np.ndarray]
    models: tuple[str, ...] = PAPER_MODELS
    fits: Fits | None = field(default=None, compare=False)


def _log_likelihoods(
    table: np.ndarray, ml: MaximumLikelihoodFilter | None, studies: Sequence[StudyArrays]
) -> dict[str, float | None]:
    """Return step 19's data terms summed over studies; None stands for -inf (JSON has none)."""
    pairs = {"csf_uniform": (table, UNIFORM_PRIOR), "csf_informed": (table, INFORMED_PRIOR)}
    if ml is not None:
        pairs["csf_ml"] = (ml.table_, ml.prior_)
    out: dict[str, float | None] = {}
    for name, (tab, prior) in pairs.items():
        total = sum(
            log_likelihood(tab, prior, s.histograms.astype(float), s.p_l, s.lengths)
            for s in studies
        )
        out[name] = float(total) if np.isfinite(total) else None
    return out


def _pooled(studies: Sequence[StudyArrays]) -> tuple[np.ndarray, np.ndarray]:
    """Return the sequences of several studies as one (S, T, 1, 3) histogram and p_l pair.

    Every (monologue, object) sequence becomes a monologue with one object, so that ids of
    different studies never meet and the likelihood is the sum over the studies.
    """
    t_max = max(int(s.p_l.shape[1]) for s in studies)
    parts_h, parts_p = [], []
    for s in studies:
        m, t, o, _ = s.p_l.shape
        beyond = np.arange(t)[None, :] >= s.lengths[:, None]
        h = np.where(beyond[:, :, None, None], 0, s.histograms).astype(float)
        p = np.where(beyond[:, :, None, None], 0.0, s.p_l)
        pad = ((0, 0), (0, t_max - t), (0, 0))
        parts_h.append(np.pad(h.transpose(0, 2, 1, 3).reshape(m * o, t, 3), pad))
        parts_p.append(np.pad(p.transpose(0, 2, 1, 3).reshape(m * o, t, 3), pad))
    return (
        np.concatenate(parts_h)[:, :, None, :],
        np.concatenate(parts_p)[:, :, None, :],
    )


def predict_study(
    study: StudyArrays,
    *,
    seed: int = 0,
    alpha: float = 0.0,
    fsm: str = "W",
    ml_alpha: float = 0.0,
    ml: bool = True,
    train: Sequence[StudyArrays] = (),
    progress: Progress | None = None,
) -> tuple[Predictions, np.ndarray]:
    """Run the models over a study by protocol steps 4-10, 13-18, with train 20, with cues 23.

    The multimodal models (the study's ``p_c`` given) follow the others, leave-one-out on the
    study itself even with training studies (those have no cues).

    Parameters
    ----------
    ml : bool
        Include csf_ml (protocol 2); False gives the five models of protocol 1 only.
    train : sequence of StudyArrays
        Training studies (step 20); the CSFs are then trained on them and predict the whole
        study, and the leave-one-out CSFs follow as ``*_loo``.

    Returns
    -------
    (predictions, per_sequence_counts)
        ``per_sequence_counts`` has shape (M, O, 3, 3, 3) for the study itself; its sum is the
        study's full-data counts.
    """
    n_monologues, t_max, n_objects, _ = study.p_l.shape
    histograms = study.histograms.astype(float)
    per_sequence = sequence_counts(histograms, study.p_l)
    fold_tables = table_from_counts(leave_one_out_counts(per_sequence), alpha)

    # One sequence per (monologue, object), monologue-major: the order of protocol step 10.
    sequences = study.p_l.transpose(0, 2, 1, 3).reshape(n_monologues * n_objects, t_max, 3)
    tables = fold_tables.reshape(n_monologues * n_objects, 3, 3, 3)
    loo = {
        "csf_uniform": filter_beliefs(tables, sequences, np.asarray(UNIFORM_PRIOR)),
        "csf_informed": filter_beliefs(tables, sequences, np.asarray(INFORMED_PRIOR)),
    }
    full_ml = None
    if ml:
        full_ml = MaximumLikelihoodFilter(ml_alpha).fit(histograms, study.p_l, study.lengths)
        folds = leave_one_out_fits(
            histograms, study.p_l, study.lengths, ml_alpha=ml_alpha, full=full_ml,
            progress=progress,
        )  # fmt: skip
        loo["csf_ml"] = filter_beliefs(
            folds.tables.reshape(-1, 3, 3, 3), sequences, folds.priors.reshape(-1, 3)
        )
    fsm_beliefs = filter_beliefs(fsm_table(fsm), sequences, np.asarray(FSM_PRIOR))
    if train:
        train_counts = sum(
            sequence_counts(s.histograms.astype(float), s.p_l).sum(axis=(0, 1)) for s in train
        )
        train_table = table_from_counts(train_counts, alpha)
        trained = {
            "csf_uniform": filter_beliefs(train_table, sequences, np.asarray(UNIFORM_PRIOR)),
            "csf_informed": filter_beliefs(train_table, sequences, np.asarray(INFORMED_PRIOR)),
        }
        train_ml = None
        if ml:
            pooled_h, pooled_p = _pooled(train)
            train_ml = MaximumLikelihoodFilter(ml_alpha).fit(pooled_h, pooled_p)
            trained["csf_ml"] = filter_beliefs(train_ml.table_, sequences, train_ml.prior_)
        beliefs_grid = {**trained, "fsm": fsm_beliefs, **{f"{k}_loo": v for k, v in loo.items()}}
        models = TRANSFER_MODELS if ml else (*PAPER_MODELS, "csf_uniform_loo", "csf_informed_loo")
        fits = Fits(
            table=train_table,
            counts=train_counts,
            table_ml=None if train_ml is None else train_ml.table_,
            prior_ml=None if train_ml is None else train_ml.prior_,
            log_likelihood=_log_likelihoods(train_table, train_ml, train),
        )
    else:
        beliefs_grid = {**loo, "fsm": fsm_beliefs}
        models = MODELS if ml else PAPER_MODELS
        counts = per_sequence.sum(axis=(0, 1))
        table = table_from_counts(counts, alpha)
        fits = Fits(
            table=table,
            counts=counts,
            table_ml=None if full_ml is None else full_ml.table_,
            prior_ml=None if full_ml is None else full_ml.prior_,
            log_likelihood=_log_likelihoods(table, full_ml, [study]),
        )
    if study.p_c is not None:
        multimodal = multimodal_fits(
            histograms, study.p_l, study.p_c, study.lengths, alpha=alpha, ml_alpha=ml_alpha,
            ml=ml, progress=progress,
        )  # fmt: skip
        beliefs_grid |= multimodal.beliefs
        models = (*models, *multimodal.models)
        fits = Fits(
            table=fits.table,
            counts=fits.counts,
            table_ml=fits.table_ml,
            prior_ml=fits.prior_ml,
            log_likelihood=fits.log_likelihood | multimodal.log_likelihood,
            multimodal=multimodal,
        )

    counts = study.histograms.transpose(0, 2, 1, 3).reshape(n_monologues * n_objects, t_max, 3)
    size = counts.sum(axis=-1)
    step = np.arange(t_max)[None, :]
    length = np.repeat(study.lengths, n_objects)[:, None]
    evaluated = (size > 0) & (step < length)
    seq_index, t_index = np.nonzero(evaluated)
    n = len(seq_index)

    crowd_counts = counts[seq_index, t_index]
    truth = argmax_first(crowd_counts)
    beliefs = {name: grid[seq_index, t_index] for name, grid in beliefs_grid.items()}
    predicted = {name: argmax_first(b) for name, b in beliefs.items()}
    predicted["random"] = np.random.default_rng(seed).integers(0, 3, size=n)
    beliefs["random"] = np.full((n, 3), 1 / 3)
    predicted["always_f"] = np.full(n, 2)
    beliefs["always_f"] = np.tile(np.eye(3)[2], (n, 1))
    predictions = Predictions(
        monologue=seq_index // n_objects,
        object=seq_index % n_objects,
        utterance=t_index + 1,
        sequence=seq_index,
        truth=truth,
        crowd_counts=crowd_counts,
        p_l=study.p_l.transpose(0, 2, 1, 3).reshape(-1, t_max, 3)[seq_index, t_index],
        beliefs={m: beliefs[m] for m in models},
        predicted={m: predicted[m] for m in models},
        models=tuple(models),
        fits=fits,
    )
    return predictions, per_sequence


def evaluate(
    linguistic: pd.DataFrame,
    responses: pd.DataFrame,
    *,
    seed: int = 0,
    alpha: float = 0.0,
    fsm: str = "W",
    q1_only: str = "in_focus",
    bootstrap: int = 1000,
    epsilon: float = DEFAULT_EPSILON,
    ml_alpha: float = 0.0,
    ml: bool = True,
    train: Sequence[TrainingSet] = (),
    progress: Progress | None = None,
    linguistic_source: str = "linguistic.csv",
    responses_source: str = "responses.csv",
    forms: pd.DataFrame | None = None,
    forms_source: str = "forms.csv",
    cues: pd.DataFrame | None = None,
    cues_source: str = "cues.csv",
) -> EvaluationResult:
    """Evaluate the models on a study and return the result ``evaluation.json`` holds.

    Parameters
    ----------
    linguistic, responses : DataFrame
        The two input tables of docs/design.md "File formats"; q2 may hold lists or ";"-joined text.
    seed : int
        Seeds the random baseline (protocol step 9) and, through ``[seed, 1]``, the bootstrap.
    alpha : float
        Additive smoothing of the CSF table.
    fsm : {"W", "D"}
        FSM variant.
    q1_only : {"in_focus", "exclude"}
        Coding of an object chosen for Q1 but not in Q2.
    bootstrap : int
        Replicates of the sequence bootstrap (0 to skip).
    epsilon : float
        Smoothing towards uniform of the beliefs scored by log-loss.
    ml_alpha : float
        β of protocol step 16 (smoothing of csf_ml).
    ml : bool
        Include csf_ml; False runs the five models of protocol 1 (faster, e.g. for planning).
    train : sequence of TrainingSet
        Studies to train on (protocol step 20), each parsed and checked like the test study;
        problems name the training set's own sources (``TrainingSet.name`` + ``:linguistic``
        or ``:responses`` unless the CLI passes file names through the frames' attrs).
    progress : callable(done, total, stage), optional
        Called after each batch of csf_ml folds (stage "csf_ml folds") and each chunk of
        bootstrap replicates ("bootstrap replicates"); it changes no number.
    forms : DataFrame, optional
        The counted referring expressions (forms.csv); given, the result holds the form models
        of protocol 3 (``referring_forms``) and records protocol 3.
    cues : DataFrame, optional
        The cues per monologue x step x object (cues.csv); given, the multimodal models of
        protocol 3 step 23 follow the others and protocol 3 is recorded.

    Returns
    -------
    EvaluationResult
        Its ``to_dict()`` is JSON-serialisable, schema ``givenness.evaluation/1``; identical for
        any row order.

    Raises
    ------
    InputError
        If either table (or a training set's) is invalid.
    """
    check_q1_only(q1_only)
    fsm_table(fsm)
    if not 0 <= epsilon < 1:
        raise ValueError("epsilon must be in [0, 1)")
    if not ml_alpha >= 0:
        raise ValueError("ml_alpha must be >= 0")
    problems: list[str] = []
    train_arrays = []
    for training in train:
        sources = training_sources(training)
        try:
            train_table, train_parsed = parse_inputs(
                training.linguistic,
                training.responses,
                linguistic_source=sources[0],
                responses_source=sources[1],
            )
        except InputError as error:
            problems += error.problems
            continue
        train_arrays.append(study_arrays(train_table, train_parsed, q1_only=q1_only))
    try:
        table, parsed = parse_inputs(
            linguistic,
            responses,
            linguistic_source=linguistic_source,
            responses_source=responses_source,
        )
    except InputError as error:
        problems = error.problems + problems
    forms_table = None
    if forms is not None and not problems:
        forms_table, forms_problems = parse_forms(forms, table, forms_source)
        problems += forms_problems
    p_c = None
    if cues is not None and not problems:
        p_c, cue_problems = parse_cues(cues, table, cues_source)
        problems += cue_problems
    if problems:
        raise InputError(problems)
    options = Options(
        protocol=PROTOCOL_VERSION if forms is None and cues is None else FORMS_PROTOCOL_VERSION,
        seed=int(seed),
        alpha=float(alpha),
        fsm=fsm,
        q1_only=q1_only,
        bootstrap=int(bootstrap),
        epsilon=float(epsilon),
        ml_alpha=float(ml_alpha),
        train=tuple(t.record() for t in train) if train else None,
    )
    study = study_arrays(table, parsed, q1_only=q1_only, p_c=p_c)
    return evaluate_study(
        study,
        options=options,
        ml=ml,
        train=train_arrays,
        progress=progress,
        forms=forms_table,
        forms_source=forms_source,
    )


def training_sources(training: TrainingSet) -> tuple[str, str]:
    """Return the names problems of a training set's two tables are reported under.

    A frame read from a file by io.read_table carries the file name in ``attrs["source"]``.
    """
    return (
        training.linguistic.attrs.get("source", f"{training.name}:linguistic"),
        training.responses.attrs.get("source", f"{training.name}:responses"),
    )


def evaluate_study(
    study: StudyArrays,
    *,
    options: Options,
    ml: bool = True,
    train: Sequence[StudyArrays] = (),
    progress: Progress | None = None,
    forms: FormsTable | None = None,
    forms_source: str = "forms.csv",
) -> EvaluationResult:
    """Evaluate already-built study arrays with the options it records; see :func:`evaluate`."""
    form_result = None
    if forms is not None:
        form_result = referring_forms(
            monologues=study.monologues,
            objects=study.objects,
            lengths=study.lengths,
            p_l=study.p_l,
            beliefs=uniform_fold_beliefs(study, alpha=options.alpha),
            forms=forms,
            source=forms_source,
        )
    predictions, _ = predict_study(
        study,
        seed=options.seed,
        alpha=options.alpha,
        fsm=options.fsm,
        ml_alpha=options.ml_alpha or 0.0,
        ml=ml,
        train=train,
        progress=progress,
    )
    models = predictions.models
    fits = predictions.fits
    hits = {m: predictions.predicted[m] == predictions.truth for m in models}
    return EvaluationResult(
        models=tuple(models),
        predictions=_prediction_rows(study, predictions),
        accuracy={m: accuracy(hits[m]) for m in models},
        comparisons=tuple(compare_all(hits)),
        table=fits.table,
        counts=fits.counts,
        n_participants=study.n_participants,
        n_excluded=study.n_excluded,
        options=options,
        table_ml=fits.table_ml,
        prior_ml=fits.prior_ml,
        log_likelihood=fits.log_likelihood,
        table_mm=None if fits.multimodal is None else fits.multimodal.table_mm,
        counts_mm=None if fits.multimodal is None else fits.multimodal.counts_mm,
        table_mm_ml=None if fits.multimodal is None else fits.multimodal.table_mm_ml,
        prior_mm_ml=None if fits.multimodal is None else fits.multimodal.prior_mm_ml,
        **_beyond_the_paper(study, predictions, hits, options, progress=progress),
        referring_forms=form_result,
    )


def uniform_fold_beliefs(study: StudyArrays, *, alpha: float) -> np.ndarray:
    """Return csf_uniform's leave-one-out belief after every step, shape (M, T, O, 3)."""
    n_monologues, t_max, n_objects, _ = study.p_l.shape
    per_sequence = sequence_counts(study.histograms.astype(float), study.p_l)
    tables = table_from_counts(leave_one_out_counts(per_sequence), alpha)
    sequences = study.p_l.transpose(0, 2, 1, 3).reshape(n_monologues * n_objects, t_max, 3)
    beliefs = filter_beliefs(
        tables.reshape(-1, 3, 3, 3), sequences, np.asarray(UNIFORM_PRIOR)
    )  # fmt: skip
    return beliefs.reshape(n_monologues, n_objects, t_max, 3).transpose(0, 2, 1, 3)


def _prediction_rows(study: StudyArrays, predictions: Predictions) -> tuple[PredictionRow, ...]:
    """Return the predictions as the rows evaluation.json holds."""
    statuses = np.asarray(COGNITIVE_STATUSES, dtype=object)
    monologue = np.asarray(study.monologues, dtype=object)[predictions.monologue]
    obj = np.asarray(study.objects, dtype=object)[predictions.object]
    truth = statuses[predictions.truth]
    n_responses = predictions.crowd_counts.sum(axis=1).tolist()
    crowd_counts = predictions.crowd_counts.tolist()
    models = predictions.models
    predicted = {m: statuses[predictions.predicted[m]].tolist() for m in models}
    beliefs = {m: predictions.beliefs[m].tolist() for m in models}
    p_l = predictions.p_l.tolist()
    utterance = predictions.utterance.tolist()
    cues = [None] * len(utterance)
    if study.p_c is not None:
        n_objects = len(study.objects)
        cues = study.p_c[
            predictions.monologue, predictions.utterance - 1, predictions.sequence % n_objects
        ].tolist()
    return tuple(
        PredictionRow(
            monologue=monologue[i],
            object=obj[i],
            utterance=utterance[i],
            truth=truth[i],
            n_responses=n_responses[i],
            predicted={m: predicted[m][i] for m in models},
            beliefs={m: beliefs[m][i] for m in models},
            crowd=crowd_counts[i],
            linguistic=p_l[i],
            cues=cues[i],
        )
        for i in range(len(utterance))
    )


def _beyond_the_paper(
    study: StudyArrays,
    predictions: Predictions,
    hits: dict[str, np.ndarray],
    options: Options,
    *,
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Return the result's fields added to the paper's: F1, scores, breakdowns, bootstrap."""
    MODELS = predictions.models
    confusion = {m: confusion_matrix(predictions.truth, predictions.predicted[m]) for m in MODELS}
    scores = {m: status_scores(confusion[m]) for m in MODELS}
    linguistic = argmax_first(predictions.p_l)
    t_max = int(study.lengths.max())
    by_utterance, by_linguistic = {}, {}
    for m in MODELS:
        groups = np.concatenate([predictions.utterance - 1, t_max + linguistic])
        right = np.bincount(groups, weights=np.tile(hits[m], 2), minlength=t_max + 3)
        size = np.bincount(groups, minlength=t_max + 3)
        grouped = accuracies(np.rint(right), size)
        by_utterance[m] = tuple(grouped[:t_max])
        by_linguistic[m] = {
            status: grouped[t_max + k] for k, status in enumerate(LINGUISTIC_STATUSES)
        }
    sequences, position = np.unique(predictions.sequence, return_inverse=True)
    size = np.bincount(position, minlength=len(sequences))
    correct = {m: np.bincount(position, weights=hits[m], minlength=len(sequences)) for m in MODELS}
    crowd = predictions.crowd_counts / predictions.crowd_counts.sum(axis=1, keepdims=True)
    rng = np.random.default_rng([options.seed, 1])
    intervals = sequence_bootstrap(
        correct,
        size,
        resamples=options.bootstrap,
        rng=rng,
        progress=None
        if progress is None
        else lambda done, total: progress(done, total, "bootstrap replicates"),
    )
    epsilon = options.epsilon
    return {
        "n_predictions": len(predictions.truth),
        "n_datapoints_dropped": study.n_dropped,
        "monologues": {m: int(t) for m, t in zip(study.monologues, study.lengths, strict=True)},
        "objects": tuple(study.objects),
        "confusion": confusion,
        "per_status": scores,
        "macro_f1": {m: macro_f1(scores[m]) for m in MODELS},
        "probabilistic": ProbabilisticSummary(
            epsilon=epsilon,
            scores={
                m: probabilistic_scores(
                    predictions.beliefs[m], predictions.truth, crowd, epsilon=epsilon
                )
                for m in MODELS
            },
        ),
        "accuracy_by_utterance": by_utterance,
        "accuracy_by_linguistic": by_linguistic,
        "bootstrap": intervals,
    }
