"""Scores of one model's predictions: accuracy with its interval, confusion, F1, log-loss, Brier."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from statsmodels.stats.proportion import proportion_confint

from .statuses import COGNITIVE_STATUSES


@dataclass(frozen=True)
class Accuracy:
    """Correct predictions out of n, with the 95% Clopper-Pearson interval."""

    correct: int
    n: int
    accuracy: float | None
    ci95: tuple[float, float] | None

    def to_dict(self) -> dict:
        """Return a JSON-safe dict."""
        return {
            "correct": self.correct,
            "n": self.n,
            "accuracy": self.accuracy,
            "ci95": None if self.ci95 is None else list(self.ci95),
        }

    @classmethod
    def from_dict(cls, data: dict) -> Accuracy:
        """Return the accuracy read from a dict of to_dict's keys (others are ignored)."""
        ci = data["ci95"]
        return cls(data["correct"], data["n"], data["accuracy"], None if ci is None else tuple(ci))


def accuracy(correct: np.ndarray) -> Accuracy:
    """Return the accuracy of a boolean vector of hits with its Clopper-Pearson interval."""
    hits = np.asarray(correct, dtype=bool)
    n, k = int(hits.size), int(hits.sum())
    if n == 0:
        return Accuracy(0, 0, None, None)
    low, high = proportion_confint(k, n, alpha=0.05, method="beta")
    # statsmodels returns nan at the boundaries k = 0 and k = n, where the interval is closed.
    low = 0.0 if k == 0 else float(low)
    high = 1.0 if k == n else float(high)
    return Accuracy(k, n, k / n, (low, high))


def accuracies(correct: np.ndarray, n: np.ndarray) -> list[Accuracy]:
    """Return the accuracy and Clopper-Pearson interval of many (correct, n) pairs at once."""
    correct = np.asarray(correct, dtype=np.int64)
    n = np.asarray(n, dtype=np.int64)
    safe = np.maximum(n, 1)
    low, high = proportion_confint(correct, safe, alpha=0.05, method="beta")
    low = np.where(correct == 0, 0.0, low)
    high = np.where(correct == n, 1.0, high)
    return [
        Accuracy(int(k), int(m), k / m, (float(lo), float(hi))) if m else Accuracy(0, 0, None, None)
        for k, m, lo, hi in zip(correct, n, np.atleast_1d(low), np.atleast_1d(high), strict=True)
    ]


def confusion_matrix(truth: np.ndarray, predicted: np.ndarray) -> np.ndarray:
    """Return the 3x3 matrix of counts, rows the true status and columns the predicted one."""
    truth = np.asarray(truth, dtype=np.int64)
    predicted = np.asarray(predicted, dtype=np.int64)
    return np.bincount(truth * 3 + predicted, minlength=9).reshape(3, 3)


@dataclass(frozen=True)
class StatusScores:
    """Precision, recall and F1 of one status (0 where undefined, as scikit-learn does)."""

    precision: float
    recall: float
    f1: float
    support: int

    def to_dict(self) -> dict:
        """Return a JSON-safe dict."""
        return asdict(self)


def status_scores(confusion: np.ndarray) -> dict[str, StatusScores]:
    """Return precision, recall, F1 and support of each status from a confusion matrix."""
    scores = {}
    for k, status in enumerate(COGNITIVE_STATUSES):
        hit = float(confusion[k, k])
        predicted = float(confusion[:, k].sum())
        actual = float(confusion[k, :].sum())
        precision = hit / predicted if predicted else 0.0
        recall = hit / actual if actual else 0.0
        f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
        scores[status] = StatusScores(precision, recall, f1, int(actual))
    return scores


def macro_f1(scores: dict[str, StatusScores]) -> float:
    """Return the unweighted mean F1 over the three statuses."""
    return float(np.mean([s.f1 for s in scores.values()]))


# The scores of ProbabilisticScores in the order reports show them.
SCORE_NAMES = ("log_loss_majority", "log_loss_crowd", "brier_majority", "brier_crowd")


@dataclass(frozen=True)
class ProbabilisticScores:
    """Mean log-loss (natural log) and multiclass Brier score against two kinds of truth.

    ``*_majority`` scores the belief against the one-hot majority status; ``*_crowd`` against the
    crowd's own answer distribution (log-loss is then a cross-entropy). Log-loss uses the belief
    smoothed by ``epsilon`` towards uniform; Brier uses it unsmoothed.
    """

    log_loss_majority: float
    log_loss_crowd: float
    brier_majority: float
    brier_crowd: float
    epsilon: float

    def to_dict(self) -> dict:
        """Return a JSON-safe dict."""
        return asdict(self)


def probabilistic_scores(
    beliefs: np.ndarray, truth: np.ndarray, crowd: np.ndarray, *, epsilon: float
) -> ProbabilisticScores:
    """Score beliefs (n, 3) against majority indices (n,) and crowd distributions (n, 3)."""
    beliefs = np.asarray(beliefs, dtype=float)
    if beliefs.shape[0] == 0:
        nan = float("nan")
        return ProbabilisticScores(nan, nan, nan, nan, epsilon)
    onehot = np.eye(3)[np.asarray(truth, dtype=np.int64)]
    smoothed = (1 - epsilon) * beliefs + epsilon / 3
    log_p = np.log(smoothed)
    return ProbabilisticScores(
        log_loss_majority=float(-(onehot * log_p).sum(axis=1).mean()),
        log_loss_crowd=float(-(crowd * log_p).sum(axis=1).mean()),
        brier_majority=float(((beliefs - onehot) ** 2).sum(axis=1).mean()),
        brier_crowd=float(((beliefs - crowd) ** 2).sum(axis=1).mean()),
        epsilon=float(epsilon),
    )
