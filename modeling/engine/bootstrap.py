"""Bootstrap intervals that resample whole (monologue, object) sequences of predictions."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

# Replicates drawn at a time: progress is reported after each chunk, and a chunk's draws are
# the same numbers as one draw of them all (the generator's stream is sequential).
CHUNK = 100


@dataclass(frozen=True)
class BootstrapDifference:
    """The percentile 95% interval of model a's accuracy minus model b's."""

    a: str
    b: str
    ci95: tuple[float, float]

    def to_dict(self) -> dict:
        """Return a JSON-safe dict."""
        return {"a": self.a, "b": self.b, "ci95": list(self.ci95)}


@dataclass(frozen=True)
class SequenceBootstrap:
    """Percentile 95% intervals of each model's accuracy and of each pair's difference."""

    resamples: int
    units: int
    accuracy: dict[str, tuple[float, float]]
    difference: tuple[BootstrapDifference, ...]

    def to_dict(self) -> dict:
        """Return a JSON-safe dict."""
        return {
            "method": "percentile",
            "unit": "(monologue, object) sequence",
            "resamples": self.resamples,
            "units": self.units,
            "accuracy": {k: list(v) for k, v in self.accuracy.items()},
            "difference": [d.to_dict() for d in self.difference],
        }

    @classmethod
    def from_dict(cls, data: dict) -> SequenceBootstrap:
        """Return the intervals read from a dict of to_dict's."""
        return cls(
            resamples=data["resamples"],
            units=data["units"],
            accuracy={k: tuple(v) for k, v in data["accuracy"].items()},
            difference=tuple(
                BootstrapDifference(d["a"], d["b"], tuple(d["ci95"])) for d in data["difference"]
            ),
        )


def sequence_bootstrap(
    correct: dict[str, np.ndarray],
    size: np.ndarray,
    *,
    resamples: int,
    rng: np.random.Generator,
    progress: Callable[[int, int], None] | None = None,
) -> SequenceBootstrap:
    """Resample sequences with replacement and return percentile intervals.

    Parameters
    ----------
    correct : dict of model -> ndarray (S,)
        Correct predictions of each model within each of S sequences.
    size : ndarray (S,)
        Predictions in each sequence.
    resamples : int
        Bootstrap replicates; 0 gives no intervals.
    rng : numpy.random.Generator
    progress : callable(done, total), optional
        Called after each chunk of replicates.
    """
    names = list(correct)
    units = len(size)
    if resamples <= 0 or units == 0:
        return SequenceBootstrap(int(max(resamples, 0)), units, {}, ())
    hits = np.stack([np.asarray(correct[name], dtype=float) for name in names], axis=1)
    size = np.asarray(size, dtype=float)
    rates = np.empty((resamples, len(names)))
    for begin in range(0, resamples, CHUNK):
        n = min(CHUNK, resamples - begin)
        draws = rng.integers(0, units, size=(n, units))
        offsets = np.arange(n)[:, None] * units
        weights = np.bincount((draws + offsets).ravel(), minlength=n * units)
        weights = weights.reshape(n, units).astype(float)
        rates[begin : begin + n] = (weights @ hits) / (weights @ size)[:, None]
        if progress is not None:
            progress(begin + n, resamples)

    def interval(values: np.ndarray) -> tuple[float, float]:
        low, high = np.percentile(values, [2.5, 97.5])
        return float(low), float(high)

    intervals = {name: interval(rates[:, k]) for k, name in enumerate(names)}
    differences = tuple(
        BootstrapDifference(a, b, interval(rates[:, i] - rates[:, j]))
        for i, a in enumerate(names)
        for j, b in enumerate(names)
        if j > i
    )
    return SequenceBootstrap(int(resamples), units, intervals, differences)
