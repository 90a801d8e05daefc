"""Does adding cues help, and what does it cost? Protocol 3 step 23's models on simulated studies.

(a) Quality: on simulated studies whose crowd reacts to the speaker's gaze and gestures
(``simulate_study(cues=True, cue_strength=S)``), 12 seeds at the paper's size (4 monologues x 4
utterances x 8 objects, 158 participants) and with a 10x crowd, csf_mm_ml's held-out
(leave-one-out) log-loss against csf_ml's (target: >= 5 % lower at 10x in every seed, LOO
accuracy not lower), and where the crowd ignores cues (strength 0) whether the multimodal
models are worse by more than the sequence bootstrap's interval of the accuracy difference.
The log-loss is the report's (against the majority status, beliefs smoothed by epsilon 0.01);
the cross-entropy against the crowd's answer shares is shown beside it (its floor is the
crowd's own entropy, so its relative changes are smaller).

(b) Cost: the whole evaluation (bootstrap off) of a 200 monologues x 6 utterances x 20 objects
study with 1,000,000 participants, with and without its cues, in the same run, CPU time on one
BLAS thread (target: with cues <= 2x without).

    .venv/bin/python benchmarks/cues_bench.py quality [--seeds 12] [--strength 0.5]
    .venv/bin/python benchmarks/cues_bench.py cost [--participants 1000000]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from threadpoolctl import threadpool_limits  # noqa: E402

from modeling.engine.evaluation import evaluate  # noqa: E402
from modeling.engine.simulate import simulate_study  # noqa: E402

PAPER_PARTICIPANTS = 158
TARGET_GAIN = 0.05
PAIRS = (("csf_ml", "csf_mm_ml"), ("csf_uniform", "csf_mm_uniform"), ("fsm", "fsm_mm"))


def _one(seed: int, crowd: int, strength: float, bootstrap: int) -> dict:
    """Return the scores of csf_ml and csf_mm_ml (and the other pairs) on one simulated study."""
    study = simulate_study(seed=seed, n_participants=crowd, cues=True, cue_strength=strength)
    result = evaluate(study.linguistic, study.responses, cues=study.cues, bootstrap=bootstrap)
    scores = result.probabilistic.scores
    out = {
        m: {
            "log_loss_crowd": scores[m].log_loss_crowd,
            "log_loss_majority": scores[m].log_loss_majority,
            "accuracy": result.accuracy[m].accuracy,
        }
        for pair in PAIRS
        for m in pair
    }
    differences = {(d.a, d.b): d.ci95 for d in result.bootstrap.difference}
    out["difference_ci"] = differences.get(("csf_ml", "csf_mm_ml"))
    out["n"] = result.n_predictions
    return out


def quality(seeds: int, strength: float) -> int:
    """Print (a): per seed and crowd size, held-out log-loss and accuracy with and without cues."""
    failures = 0
    for crowd_label, crowd, react in (
        ("paper size, crowd reacts", PAPER_PARTICIPANTS, strength),
        ("10x crowd, crowd reacts", 10 * PAPER_PARTICIPANTS, strength),
        ("paper size, crowd ignores cues", PAPER_PARTICIPANTS, 0.0),
        ("10x crowd, crowd ignores cues", 10 * PAPER_PARTICIPANTS, 0.0),
    ):
        print(f"\n### {crowd_label} (cue strength {react:g}, {crowd} participants)\n")
        print(
            "| seed | log-loss csf_ml | csf_mm_ml | gain % | cross-entropy (crowd) "
            "csf_ml | csf_mm_ml | accuracy csf_ml | csf_mm_ml | accuracy difference 95 % CI |"
        )
        print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |")
        gains, worse = [], 0
        start = time.perf_counter()
        for seed in range(seeds):
            r = _one(seed, crowd, react, bootstrap=1000 if react == 0 else 0)
            ml, mm = r["csf_ml"], r["csf_mm_ml"]
            gain = 1 - mm["log_loss_majority"] / ml["log_loss_majority"]
            gains.append(gain)
            ci = r["difference_ci"]
            # Worse by more than the interval: csf_ml - csf_mm_ml's interval lies above 0.
            if react == 0 and ci is not None and ci[0] > 0:
                worse += 1
            lower = mm["accuracy"] < ml["accuracy"]
            if react > 0 and crowd > PAPER_PARTICIPANTS and (gain < TARGET_GAIN or lower):
                failures += 1
            shown = "" if ci is None else f"[{100 * ci[0]:.1f}, {100 * ci[1]:.1f}]"
            print(
                f"| {seed} | {ml['log_loss_majority']:.4f} | {mm['log_loss_majority']:.4f} | "
                f"{100 * gain:.1f} | {ml['log_loss_crowd']:.4f} | "
                f"{mm['log_loss_crowd']:.4f} | {100 * ml['accuracy']:.1f} | "
                f"{100 * mm['accuracy']:.1f} | {shown} |"
            )
        print(
            f"\nlog-loss gain of csf_mm_ml over csf_ml: min {100 * min(gains):.1f} %, "
            f"median {100 * sorted(gains)[len(gains) // 2]:.1f} %, max {100 * max(gains):.1f} %"
            f" ({time.perf_counter() - start:.0f} s wall)"
        )
        if react == 0:
            print(f"seeds where csf_mm_ml is worse by more than the interval: {worse}")
    print(f"\n10x-crowd seeds missing the target (gain >= 5 %, accuracy not lower): {failures}")
    return 0 if failures == 0 else 1


class _FoldClock:
    """Time each leave_one_out_fits call of an evaluation and count its folds' passes."""

    def __init__(self) -> None:
        self.calls: list[dict] = []

    def __enter__(self) -> _FoldClock:
        from modeling.engine import evaluation, leave_one_out, multimodal

        real = leave_one_out.leave_one_out_fits

        def timed(histograms, p_l, *args, **kwargs):
            begin = time.process_time()
            fits = real(histograms, p_l, *args, **kwargs)
            self.calls.append(
                {
                    "symbols": p_l.shape[-1],
                    "seconds": time.process_time() - begin,
                    "passes": float(fits.iterations.mean()),
                    "folds": fits.iterations.size,
                }
            )
            return fits

        self._patched = [(m, m.leave_one_out_fits) for m in (evaluation, multimodal)]
        for module, _ in self._patched:
            module.leave_one_out_fits = timed
        return self

    def __exit__(self, *exc) -> None:
        for module, real in self._patched:
            module.leave_one_out_fits = real


def cost(participants: int) -> int:
    """Print (b): CPU time of the whole evaluation with and without cues on the same study.

    Beside it, the floor the design sets: csf_mm_ml's folds are csf_ml's code on nine symbols
    instead of three (docs/design.md step 23), whose prefix tree has more nodes, so one pass over
    a fold costs more; the ratio it would take if csf_mm_ml's folds needed no more passes each
    than csf_ml's is printed with the passes and the cost of one.
    """
    start = time.perf_counter()
    study = simulate_study(
        n_monologues=200,
        n_utterances=6,
        n_objects=20,
        n_participants=participants,
        seed=1,
        cues=True,
        cue_strength=0.5,
    )
    print(f"simulated in {time.perf_counter() - start:.1f} s")
    times, folds = {}, {}
    for name, cues in (("without cues", None), ("with cues", study.cues)):
        begin, wall = time.process_time(), time.perf_counter()
        with _FoldClock() as clock:
            evaluate(study.linguistic, study.responses, cues=cues, bootstrap=0)
        times[name] = time.process_time() - begin
        folds.update({call["symbols"]: call for call in clock.calls})
        print(f"{name}: CPU {times[name]:.1f} s (wall {time.perf_counter() - wall:.1f} s)")
    ratio = times["with cues"] / times["without cues"]
    print(f"ratio {ratio:.2f}x (target <= 2x)")
    ml, mm = folds[3], folds[9]
    pass_ml = ml["seconds"] / (ml["passes"] * ml["folds"])
    pass_mm = mm["seconds"] / (mm["passes"] * mm["folds"])
    for label, call, one in (("csf_ml", ml, pass_ml), ("csf_mm_ml", mm, pass_mm)):
        print(
            f"{label} folds: CPU {call['seconds']:.1f} s, {call['passes']:.1f} passes a fold, "
            f"{1000 * one:.3f} ms a pass"
        )
    saved = (mm["passes"] - ml["passes"]) * mm["folds"] * pass_mm
    floor = (times["with cues"] - saved) / times["without cues"]
    print(
        f"one pass of csf_mm_ml costs {pass_mm / pass_ml:.2f}x one of csf_ml; with as few passes "
        f"a fold as csf_ml the ratio would be {floor:.2f}x"
    )
    return 0 if ratio <= 2 else 1


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    q = commands.add_parser("quality")
    q.add_argument("--seeds", type=int, default=12)
    q.add_argument("--strength", type=float, default=0.5)
    c = commands.add_parser("cost")
    c.add_argument("--participants", type=int, default=1_000_000)
    args = parser.parse_args()
    with threadpool_limits(limits=1):
        if args.command == "quality":
            return quality(args.seeds, args.strength)
        return cost(args.participants)


if __name__ == "__main__":
    sys.exit(main())
