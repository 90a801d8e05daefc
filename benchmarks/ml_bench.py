"""Benchmark of csf_ml (docs/design.md protocol 2): full fit and every leave-one-out fold.

Usage: .venv/bin/python benchmarks/ml_bench.py [--participants 100000] [--skip-large]
(a) the paper's size, 4 monologues x 4 utterances x 8 objects, 158 participants: 32 folds;
(b) 200 monologues x 6 utterances x 20 objects: 4,000 folds.
CPU time of this process (one core: BLAS is held to one thread before numpy loads) and the
process's peak RSS (resource.getrusage), which includes simulating the study.
"""

import argparse
import os
import resource
import sys
import time
from pathlib import Path

for variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(variable, "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from modeling.engine import simulate_study  # noqa: E402
from modeling.engine.inputs import parse_inputs  # noqa: E402
from modeling.engine.leave_one_out import leave_one_out_fits  # noqa: E402
from modeling.engine.ml import MaximumLikelihoodFilter  # noqa: E402
from modeling.engine.study import study_arrays  # noqa: E402


def measure(title: str, study) -> None:
    """Print the full fit's and all folds' CPU time for one study."""
    arrays = study_arrays(*parse_inputs(study.linguistic, study.responses))
    histograms = arrays.histograms.astype(float)
    start = time.process_time()
    full = MaximumLikelihoodFilter().fit(histograms, arrays.p_l, arrays.lengths)
    fit_time = time.process_time() - start
    start = time.process_time()
    folds = leave_one_out_fits(histograms, arrays.p_l, arrays.lengths, full=full)
    folds_time = time.process_time() - start
    m, t, o = arrays.p_l.shape[:3]
    evaluations = folds.iterations.ravel()
    print(
        f"({title}) {m} monologues x {t} utterances x {o} objects, "
        f"{len(study.responses):,} participants, {m * o:,} folds"
    )
    print(f"    full fit (L-BFGS-B, {full.n_iter_} iterations)   {fit_time:8.2f} s CPU")
    print(
        f"    all folds                              {folds_time:8.2f} s CPU "
        f"(evaluations per fold: median {int(sorted(evaluations)[len(evaluations) // 2])}, "
        f"max {int(evaluations.max())}; {folds.fallback} finished by L-BFGS-B)"
    )
    print(f"    total                                  {fit_time + folds_time:8.2f} s CPU")


def main() -> None:
    """Run the benchmark and print its figures."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--participants", type=int, default=100_000)
    parser.add_argument("--skip-large", action="store_true")
    args = parser.parse_args()
    measure("a", simulate_study(seed=0))
    if not args.skip_large:
        large = simulate_study(
            n_monologues=200,
            n_utterances=6,
            n_objects=20,
            n_participants=args.participants,
            seed=1,
        )
        measure("b", large)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak RSS {peak:,.0f} MiB")


if __name__ == "__main__":
    main()
