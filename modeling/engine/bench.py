"""Benchmark of training and evaluation at paper size, at large size, and against the naive path."""

from __future__ import annotations

import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
import tracemalloc
from collections.abc import Callable

from threadpoolctl import threadpool_limits

from .counts import leave_one_out_counts, sequence_counts
from .evaluation import evaluate
from .filter import CognitiveStatusFilter, table_from_counts
from .inputs import parse_inputs
from .io import write_engine_csvs
from .reference import evaluate_naive
from .simulate import simulate_study
from .study import study_arrays

# The engine's figures are for one core: BLAS's own threads would add their spinning to the
# process's CPU time on a loaded machine and make equal work look unequal.
ONE_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _timed(function: Callable[[], object], repeat: int = 1) -> tuple[float, object]:
    """Return the best CPU time of several runs and the last result.

    CPU time of this process, not wall time, so that other jobs on a shared machine do not
    inflate the figure; the engine is single-threaded, so the two agree on an idle machine.
    """
    best, result = float("inf"), None
    for _ in range(repeat):
        start = time.process_time()
        result = function()
        best = min(best, time.process_time() - start)
    return best, result


def _peak_bytes(function: Callable[[], object]) -> int:
    """Return the peak memory traced while running function (numpy buffers included)."""
    tracemalloc.start()
    try:
        function()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def _machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}"


def _study_figures(title: str, study, repeat: int) -> None:
    """Print training, leave-one-out and evaluation time and peak memory for one study."""
    linguistic, responses = study.linguistic, study.responses
    table, parsed = parse_inputs(linguistic, responses)
    arrays = study_arrays(table, parsed)
    histograms = arrays.histograms.astype(float)

    parse_time, _ = _timed(lambda: study_arrays(*parse_inputs(linguistic, responses)), repeat)
    fit_time, _ = _timed(lambda: CognitiveStatusFilter().fit(histograms, arrays.p_l), repeat)
    pass_time, per_sequence = _timed(lambda: sequence_counts(histograms, arrays.p_l), repeat)
    folds_time, _ = _timed(lambda: table_from_counts(leave_one_out_counts(per_sequence)), repeat)
    # Each model family on its own, so that a figure names the work it measures: the paper's
    # five models (protocol 1, what the naive path computes too), then what protocol 2 adds.
    paper_time, _ = _timed(lambda: evaluate(linguistic, responses, ml=False, bootstrap=0), repeat)
    ml_time, _ = _timed(lambda: evaluate(linguistic, responses, bootstrap=0), repeat)
    bootstrap_time, _ = _timed(lambda: evaluate(linguistic, responses, ml=False), repeat)
    whole_time, evaluation = _timed(lambda: evaluate(linguistic, responses), repeat)
    cues = study.cues
    # Protocol 3's multimodal family on the same study and its cues, in the same run.
    cues_time, _ = _timed(lambda: evaluate(linguistic, responses, cues=cues, bootstrap=0), repeat)
    wall_start = time.perf_counter()
    evaluate(linguistic, responses)
    wall_time = time.perf_counter() - wall_start
    peak = _peak_bytes(lambda: evaluate(linguistic, responses))
    m, t, o = arrays.p_l.shape[:3]
    n_folds = m * o
    print(
        f"({title}) {m} monologues x {t} utterances x {o} objects, "
        f"{len(responses):,} participants, {n_folds:,} folds, "
        f"{evaluation.n_predictions:,} predictions"
    )
    lines = (
        ("parse + histograms", parse_time, ""),
        ("training (fit, all data)", fit_time, ""),
        ("one training pass (counts)", pass_time, ""),
        (
            f"all {n_folds:,} leave-one-out tables",
            folds_time,
            f" (= {folds_time / pass_time:.2f} training passes)",
        ),
        ("paper's five models", paper_time, " (no csf_ml, no bootstrap)"),
        (f"+ csf_ml's {n_folds:,} folds", ml_time - paper_time, ""),
        ("+ bootstrap, 1,000 resamples", bootstrap_time - paper_time, ""),
        ("whole evaluation", whole_time, f" (wall {wall_time:.2f} s)"),
        (
            f"+ the multimodal family ({n_folds:,} folds)",
            cues_time - ml_time,
            f" (4 models with cues; whole evaluation with cues, no bootstrap: {cues_time:.2f} s"
            f" = {cues_time / ml_time:.2f}x without)",
        ),
    )
    for label, seconds, note in lines:
        print(f"    {label:<34}{seconds * 1000:10.1f} ms{note}")
    print(f"    {'peak traced memory':<34}{peak / 2**20:10.1f} MiB")


_CHILD = """
import sys, time
from modeling.engine.cli import main
start = time.process_time()
status = main(sys.argv[1:])
cpu = time.process_time() - start
peak = next(l.split()[1] for l in open("/proc/self/status") if l.startswith("VmHWM"))
print(f"BENCH {status} {cpu} {int(peak) / 1024}", file=sys.stderr)
"""


def _cli_figures(study) -> None:
    """Print time and peak RSS of the CLI's evaluate on the study's CSVs, in a fresh process.

    The peak is the child's own VmHWM: a forked child's ru_maxrss would include the parent.
    """
    with tempfile.TemporaryDirectory() as folder:
        linguistic, responses = write_engine_csvs(study.linguistic, study.responses, folder)
        command = [
            sys.executable, "-c", _CHILD, "evaluate",
            "--linguistic", str(linguistic), "--responses", str(responses),
            "--out", os.path.join(folder, "out"),
        ]  # fmt: skip
        start = time.perf_counter()
        env = {**os.environ, **ONE_THREAD}
        done = subprocess.run(command, capture_output=True, text=True, check=False, env=env)
        wall = time.perf_counter() - start
        size = os.path.getsize(responses) / 2**20
    line = next((x for x in done.stderr.splitlines() if x.startswith("BENCH ")), None)
    if done.returncode != 0 or line is None:
        print(f"    CLI evaluate failed: {done.stderr[-500:]}")
        return
    _, _, cpu, peak = line.split()
    print(
        f"    CLI evaluate from CSV ({size:.0f} MiB responses.csv, all outputs written): "
        f"CPU {float(cpu):.1f} s (wall {wall:.1f} s with interpreter start), "
        f"peak RSS {float(peak):,.0f} MiB"
    )


def run_benchmark(*, large_participants: int = 1_000_000, naive: bool = True) -> None:
    """Print the benchmark figures: (a) paper size, (b) large study, (c) ratio to the naive path."""
    with threadpool_limits(limits=1):
        _run_benchmark(large_participants=large_participants, naive=naive)


def _run_benchmark(*, large_participants: int, naive: bool) -> None:
    print(f"machine: {_machine()}")
    print("whole evaluation = evaluate(linguistic, responses): validation, histograms, the paper's")
    print("five models and csf_ml on their folds, statistics and a 1,000-resample bootstrap;")
    print("each family's share on its own line; CPU times on one thread, best of runs.")
    print()
    # With cues, so that the multimodal family is timed on the same study; the crowd reacts to
    # them (strength 0.5).
    paper = simulate_study(seed=0, cues=True, cue_strength=0.5)
    _study_figures("a", paper, repeat=5)
    print()
    start = time.perf_counter()
    large = simulate_study(
        n_monologues=200,
        n_utterances=6,
        n_objects=20,
        n_participants=large_participants,
        seed=1,
        cues=True,
        cue_strength=0.5,
    )
    print(f"    (simulating the large study took {time.perf_counter() - start:.1f} s)")
    _study_figures("b", large, repeat=1)
    _cli_figures(large)
    del large
    print()
    if naive:
        # Equal work on both sides: the naive path computes the paper's five models and no
        # bootstrap, so the fast path is timed doing exactly that.
        medium = simulate_study(n_monologues=4, n_utterances=4, n_objects=8, n_participants=1000)
        fast_time, _ = _timed(
            lambda: evaluate(medium.linguistic, medium.responses, ml=False, bootstrap=0), 3
        )
        naive_time, _ = _timed(lambda: evaluate_naive(medium.linguistic, medium.responses))
        print(
            "(c) medium study 4 monologues x 4 utterances x 8 objects, 1,000 participants, "
            "the paper's five models on both sides: "
            f"naive {naive_time:.2f} s, fast {fast_time * 1000:.1f} ms, "
            f"ratio {naive_time / fast_time:,.0f}x"
        )
        print()
    peak_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"bench process peak RSS (includes simulating the studies): {peak_rss:,.0f} MiB")
