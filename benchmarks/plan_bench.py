"""Benchmark of the study planner: the default plan on the paper's size, timed and profiled.

The paper's shape (4 monologues of 4 utterances, 8 objects; the simulator's defaults, and a
pilot simulated in that shape) at the default grid of 8 sizes x 200 replicates; prints the
wall time of each plan (budget: under 60 s) and, with ``--profile``, the top of cProfile.

    .venv/bin/python benchmarks/plan_bench.py [--replicates 200] [--profile]
"""

import argparse
import cProfile
import pstats
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from modeling.engine.plan import (
    DEFAULT_GRID,
    design_from_inputs,
    design_from_simulator,
    plan_power,
)
from modeling.engine.simulate import simulate_study

BUDGET_S = 60.0


def main() -> None:
    """Time the default plan from the simulator's defaults and from a paper-sized pilot."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replicates", type=int, default=200)
    parser.add_argument("--profile", action="store_true", help="print cProfile's top 15")
    args = parser.parse_args()
    pilot = simulate_study(seed=0)  # 158 participants, the paper's count
    designs = {
        "simulator defaults": design_from_simulator(),
        "paper-sized pilot (shares)": design_from_inputs(pilot.linguistic, pilot.responses),
    }
    grid = ",".join(map(str, DEFAULT_GRID))
    print(f"grid {grid} x {args.replicates} replicates, pair csf_uniform vs fsm")
    for name, design in designs.items():
        profiler = cProfile.Profile() if args.profile else None
        started = time.perf_counter()
        if profiler:
            profiler.enable()
        plan = plan_power(design, replicates=args.replicates)
        if profiler:
            profiler.disable()
        elapsed = time.perf_counter() - started
        verdict = "within" if elapsed < BUDGET_S else "OVER"
        print(f"{name}: {elapsed:.2f} s ({verdict} the {BUDGET_S:.0f} s budget)")
        print(f"  {plan.answer}")
        if profiler:
            pstats.Stats(profiler).sort_stats("cumulative").print_stats(15)


if __name__ == "__main__":
    main()
