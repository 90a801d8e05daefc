"""The typed, frozen result of an evaluation: to_dict gives evaluation.json, from_dict reads it."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np

from .bootstrap import SequenceBootstrap
from .comparison import Comparison
from .form_models import ReferringForms
from .metrics import Accuracy, ProbabilisticScores, StatusScores
from .statuses import COGNITIVE_STATUSES

if TYPE_CHECKING:
    from .report import Summary

SCHEMA = "givenness.evaluation/1"
SCORING_NOTE = "log-loss scores (1 - epsilon) * belief + epsilon / 3; Brier the raw belief"


def _frozen(values, dtype=float) -> np.ndarray:
    """Return values as a read-only array, so that a result's tables cannot change under it."""
    array = np.array(values, dtype=dtype)
    array.flags.writeable = False
    return array


@dataclass(frozen=True)
class TrainedOn:
    """A training set as options.train records it: its name, fingerprint and files' sha256."""

    name: str
    fingerprint: str
    linguistic_sha256: str = ""
    responses_sha256: str = ""

    def to_dict(self) -> dict:
        """Return the record of options.train."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> TrainedOn:
        """Return the record read from options.train."""
        return cls(**data)


@dataclass(frozen=True)
class Options:
    """The options an evaluation ran with.

    ``ml_alpha`` is None in results older than csf_ml, ``train`` when no training set was given;
    evaluation.json then has no such key.
    """

    protocol: int
    seed: int
    alpha: float
    fsm: str
    q1_only: str
    bootstrap: int
    epsilon: float
    ml_alpha: float | None = None
    train: tuple[TrainedOn, ...] | None = None

    def to_dict(self) -> dict:
        """Return evaluation.json's options."""
        out = {
            "protocol": self.protocol,
            "seed": self.seed,
            "alpha": self.alpha,
            "fsm": self.fsm,
            "q1_only": self.q1_only,
            "bootstrap": self.bootstrap,
            "epsilon": self.epsilon,
        }
        if self.ml_alpha is not None:
            out["ml_alpha"] = self.ml_alpha
        if self.train is not None:
            out["train"] = [t.to_dict() for t in self.train]
        return out

    @classmethod
    def from_dict(cls, data: dict) -> Options:
        """Return the options read from evaluation.json."""
        train = data.get("train")
        return cls(
            **{k: v for k, v in data.items() if k != "train"},
            train=None if train is None else tuple(TrainedOn.from_dict(t) for t in train),
        )


@dataclass(frozen=True, slots=True)
class PredictionRow:
    """One evaluated (monologue, object, utterance): the crowd's truth and each model's output.

    ``crowd`` holds the counts of I, A and F answers, ``linguistic`` p_L, ``cues`` p_C (none,
    gaze, gesture) where the study has cues, and ``beliefs[model]`` the model's belief over
    (I, A, F).
    """

    monologue: str
    object: str
    utterance: int
    truth: str
    n_responses: int
    predicted: dict[str, str]
    beliefs: dict[str, list[float]]
    crowd: list[int]
    linguistic: list[float]
    cues: list[float] | None = None

    def to_dict(self) -> dict:
        """Return the record of evaluation.json's predictions."""
        out = {
            "monologue": self.monologue,
            "object": self.object,
            "utterance": self.utterance,
            "truth": self.truth,
            "n_responses": self.n_responses,
            "predicted": self.predicted,
            "beliefs": self.beliefs,
            "crowd": self.crowd,
            "linguistic": self.linguistic,
        }
        if self.cues is not None:
            out["cues"] = self.cues
        return out

    @classmethod
    def from_dict(cls, data: dict) -> PredictionRow:
        """Return the prediction read from a record of evaluation.json."""
        return cls(**data)

    def is_correct(self, model: str) -> bool:
        """Return whether the model predicted the crowd's majority status."""
        return self.predicted[model] == self.truth


@dataclass(frozen=True)
class ProbabilisticSummary:
    """Each model's log-loss and Brier scores, with the smoothing the log-loss used."""

    epsilon: float
    scores: dict[str, ProbabilisticScores]

    def to_dict(self) -> dict:
        """Return evaluation.json's probabilistic."""
        return {
            "epsilon": self.epsilon,
            "note": SCORING_NOTE,
            "scores": {m: s.to_dict() for m, s in self.scores.items()},
        }

    @classmethod
    def from_dict(cls, data: dict) -> ProbabilisticSummary:
        """Return the scores read from evaluation.json's probabilistic."""
        return cls(
            epsilon=data["epsilon"],
            scores={m: ProbabilisticScores(**s) for m, s in data["scores"].items()},
        )


@dataclass(frozen=True, eq=False)
class EvaluationResult:
    """Everything an evaluation found, in the paper's terms and beyond them.

    ``to_dict()`` is the content of evaluation.json key for key and in its order, and
    ``from_dict(r.to_dict()).to_dict() == r.to_dict()``.

    Attributes
    ----------
    models : tuple of str
        The models evaluated, in report order.
    predictions : tuple of PredictionRow
        Every evaluated (monologue, object, utterance), in protocol order.
    accuracy : dict of model -> Accuracy
    comparisons : tuple of Comparison
        Every pair of models, McNemar-tested and Holm-adjusted.
    table, counts : ndarray (3, 3, 3)
        The table trained on all the data, ``table[s'][l][s]``, and its counts.
    table_ml, prior_ml : ndarray (3, 3, 3) and (3,), or None
        csf_ml's table and prior trained on all the data, when csf_ml was evaluated.
    log_likelihood : dict of model -> float or None, or None
        Step 19's data term of each CSF; a None value stands for minus infinity.
    table_mm, counts_mm : ndarray (3, 9, 3) or None
        With cues (protocol step 23): the table trained on all the data with p_LC, and its
        counts; ``table_mm_ml`` and ``prior_mm_ml`` csf_mm_ml's.
    monologues : dict of monologue -> number of utterances
    confusion : dict of model -> ndarray (3, 3)
        Counts, rows the true status and columns the predicted one.
    per_status : dict of model -> dict of status -> StatusScores
    accuracy_by_utterance : dict of model -> tuple of Accuracy
        The accuracy at utterance t + 1 at index t.
    accuracy_by_linguistic : dict of model -> dict of linguistic status -> Accuracy
    """

    models: tuple[str, ...]
    predictions: tuple[PredictionRow, ...]
    accuracy: dict[str, Accuracy]
    comparisons: tuple[Comparison, ...]
    table: np.ndarray
    counts: np.ndarray
    n_participants: int
    n_excluded: int
    options: Options
    table_ml: np.ndarray | None
    prior_ml: np.ndarray | None
    log_likelihood: dict[str, float | None] | None
    n_predictions: int
    n_datapoints_dropped: int
    monologues: dict[str, int]
    objects: tuple[str, ...]
    confusion: dict[str, np.ndarray]
    per_status: dict[str, dict[str, StatusScores]]
    macro_f1: dict[str, float]
    probabilistic: ProbabilisticSummary
    accuracy_by_utterance: dict[str, tuple[Accuracy, ...]]
    accuracy_by_linguistic: dict[str, dict[str, Accuracy]]
    bootstrap: SequenceBootstrap
    referring_forms: ReferringForms | None = None
    table_mm: np.ndarray | None = None
    counts_mm: np.ndarray | None = None
    table_mm_ml: np.ndarray | None = None
    prior_mm_ml: np.ndarray | None = None

    def summary(self, target_per_cell: int | None = None) -> Summary:
        """Return the summary: ``as_text()``, ``as_markdown()`` (report.md) and ``as_html()``."""
        # report.py formats this class's fields, so it is imported where it is used.
        from .report import Summary

        return Summary(self, target_per_cell)

    def to_dict(self) -> dict:
        """Return the content of evaluation.json."""
        out = {
            "schema": SCHEMA,
            "models": list(self.models),
            "predictions": [p.to_dict() for p in self.predictions],
            "accuracy": {m: a.to_dict() for m, a in self.accuracy.items()},
            "comparisons": [c.to_dict() for c in self.comparisons],
            "table": self.table.tolist(),
            "counts": self.counts.tolist(),
        }
        if self.table_mm is not None:
            out["table_mm"] = self.table_mm.reshape(27, 3).tolist()
            out["counts_mm"] = self.counts_mm.reshape(27, 3).tolist()
        out |= {
            "n_participants": self.n_participants,
            "n_excluded": self.n_excluded,
            "options": self.options.to_dict(),
        }
        if self.table_ml is not None:
            out["table_ml"] = self.table_ml.reshape(9, 3).tolist()
        if self.prior_ml is not None:
            out["prior_ml"] = self.prior_ml.tolist()
        if self.table_mm_ml is not None:
            out["table_mm_ml"] = self.table_mm_ml.reshape(27, 3).tolist()
            out["prior_mm_ml"] = self.prior_mm_ml.tolist()
        if self.log_likelihood is not None:
            out["log_likelihood"] = dict(self.log_likelihood)
        out |= {
            "n_predictions": self.n_predictions,
            "n_datapoints_dropped": self.n_datapoints_dropped,
            "monologues": dict(self.monologues),
            "objects": list(self.objects),
            "confusion": {
                "rows": "truth",
                "columns": "predicted",
                "order": list(COGNITIVE_STATUSES),
                "matrices": {m: c.tolist() for m, c in self.confusion.items()},
            },
            "per_status": {
                m: {s: v.to_dict() for s, v in scores.items()}
                for m, scores in self.per_status.items()
            },
            "macro_f1": dict(self.macro_f1),
            "probabilistic": self.probabilistic.to_dict(),
            "accuracy_by_utterance": {
                m: [{"utterance": t + 1, **a.to_dict()} for t, a in enumerate(rows)]
                for m, rows in self.accuracy_by_utterance.items()
            },
            "accuracy_by_linguistic": {
                m: {s: a.to_dict() for s, a in by.items()}
                for m, by in self.accuracy_by_linguistic.items()
            },
            "bootstrap": self.bootstrap.to_dict(),
        }
        if self.referring_forms is not None:
            out["referring_forms"] = self.referring_forms.to_dict()
        return out

    @classmethod
    def from_dict(cls, data: dict) -> EvaluationResult:
        """Return the result read from the content of evaluation.json.

        Raises
        ------
        KeyError, TypeError, ValueError
            If data is not an evaluation of schema ``givenness.evaluation/1``.
        """
        if data["schema"] != SCHEMA:
            raise ValueError(f"schema {data['schema']!r} is not {SCHEMA!r}")
        table_ml, prior_ml = data.get("table_ml"), data.get("prior_ml")

        def optional(key: str, shape: tuple[int, ...]) -> np.ndarray | None:
            return None if data.get(key) is None else _frozen(data[key]).reshape(shape)

        return cls(
            models=tuple(data["models"]),
            predictions=tuple(PredictionRow.from_dict(p) for p in data["predictions"]),
            accuracy={m: Accuracy.from_dict(a) for m, a in data["accuracy"].items()},
            comparisons=tuple(Comparison.from_dict(c) for c in data["comparisons"]),
            table=_frozen(data["table"]).reshape(3, 3, 3),
            counts=_frozen(data["counts"]).reshape(3, 3, 3),
            n_participants=data["n_participants"],
            n_excluded=data["n_excluded"],
            options=Options.from_dict(data["options"]),
            table_ml=None if table_ml is None else _frozen(table_ml).reshape(3, 3, 3),
            prior_ml=None if prior_ml is None else _frozen(prior_ml),
            log_likelihood=data.get("log_likelihood"),
            n_predictions=data["n_predictions"],
            n_datapoints_dropped=data["n_datapoints_dropped"],
            monologues=dict(data["monologues"]),
            objects=tuple(data["objects"]),
            confusion={m: _frozen(c, np.int64) for m, c in data["confusion"]["matrices"].items()},
            per_status={
                m: {s: StatusScores(**v) for s, v in scores.items()}
                for m, scores in data["per_status"].items()
            },
            macro_f1=dict(data["macro_f1"]),
            probabilistic=ProbabilisticSummary.from_dict(data["probabilistic"]),
            accuracy_by_utterance={
                m: tuple(Accuracy.from_dict(row) for row in rows)
                for m, rows in data["accuracy_by_utterance"].items()
            },
            accuracy_by_linguistic={
                m: {s: Accuracy.from_dict(a) for s, a in by.items()}
                for m, by in data["accuracy_by_linguistic"].items()
            },
            bootstrap=SequenceBootstrap.from_dict(data["bootstrap"]),
            referring_forms=None
            if data.get("referring_forms") is None
            else ReferringForms.from_dict(data["referring_forms"]),
            table_mm=optional("table_mm", (3, 9, 3)),
            counts_mm=optional("counts_mm", (3, 9, 3)),
            table_mm_ml=optional("table_mm_ml", (3, 9, 3)),
            prior_mm_ml=optional("prior_mm_ml", (3,)),
        )
