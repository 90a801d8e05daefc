"""Benchmark import_engine_data --create and evaluate_study against the engine's CLI on the same CSVs.

Simulates a study with modeling.engine.simulate (three annotators, so the linguistic table is
fractional), writes its two CSVs, and times in one run, each as its own process with its peak
RSS: the CLI's evaluate (the baseline), then import_engine_data --create and evaluate_study
--out on a PostgreSQL database of its own (dropped at the end). It also checks that both
evaluation.json files are the same bytes.

    .venv/bin/python benchmarks/import_bench.py --participants 100000
"""

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path[:0] = [str(Path(__file__).resolve().parent), str(Path(__file__).resolve().parents[1])]

from modeling_server import ROOT, environment  # noqa: E402
from serving import fresh_database  # noqa: E402


def timed(command: list[str], env: dict) -> tuple[float, float]:
    """Run command to the end; return (wall seconds, peak RSS in MiB) of its process."""
    started = time.perf_counter()
    process = subprocess.Popen(command, cwd=ROOT, env=env, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(process.pid, 0)
    elapsed = time.perf_counter() - started
    process.returncode = os.waitstatus_to_exitcode(status)
    if process.returncode:
        raise SystemExit(f"{' '.join(command)} exited with {process.returncode}")
    return elapsed, usage.ru_maxrss / 1024  # Linux reports kilobytes


def drop_database(url: str) -> None:
    """Drop the benchmark's PostgreSQL database (a SQLite file goes with its folder)."""
    if not url.startswith("postgres"):
        return
    import psycopg

    base, name = url.rsplit("/", 1)
    with psycopg.connect(f"{base}/postgres", autocommit=True) as conn:
        conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--participants", type=int, default=100_000)
    parser.add_argument("--monologues", type=int, default=20)
    parser.add_argument("--utterances", type=int, default=6)
    parser.add_argument("--objects", type=int, default=12)
    parser.add_argument("--bootstrap", type=int, default=1000, help="both evaluations (1000)")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()

    from modeling.engine.io import write_engine_csvs
    from modeling.engine.simulate import simulate_study

    folder = Path(tempfile.mkdtemp(prefix="givenness-import-bench-"))
    sim = simulate_study(
        n_monologues=args.monologues,
        n_utterances=args.utterances,
        n_objects=args.objects,
        n_participants=args.participants,
        n_annotators=3,
        seed=args.seed,
    )
    linguistic, responses = write_engine_csvs(sim.linguistic, sim.responses, folder / "data")
    files = ["--linguistic", str(linguistic), "--responses", str(responses)]
    bootstrap = ["--bootstrap", str(args.bootstrap)]
    python = sys.executable
    url = fresh_database(f"givenness_import_bench_{os.getpid()}")
    env = environment(url, str(folder / "media"))
    try:
        subprocess.run(
            [python, "manage.py", "migrate", "--noinput", "-v", "0"], cwd=ROOT, env=env, check=True
        )
        cli = timed(
            [python, "-m", "modeling.engine", "evaluate", *files, *bootstrap,
             "--out", str(folder / "cli")],
            env,
        )  # fmt: skip
        imported = timed(
            [python, "manage.py", "import_engine_data", "bench", *files, "--create"], env
        )
        evaluated = timed(
            [python, "manage.py", "evaluate_study", "bench", *bootstrap,
             "--out", str(folder / "app")],
            env,
        )  # fmt: skip
    finally:
        drop_database(url)
    same = (folder / "cli" / "evaluation.json").read_bytes() == (
        folder / "app" / "evaluation.json"
    ).read_bytes()
    shutil.rmtree(folder, ignore_errors=True)
    n = args.participants
    print(
        f"{n:,} participants, {args.monologues} monologues x {args.utterances} utterances x "
        f"{args.objects} objects, bootstrap {args.bootstrap}, database {url.split(':')[0]}"
    )
    print(f"{'step':<40}{'wall s':>10}{'peak RSS MiB':>14}")
    for label, (seconds, rss) in (
        ("CLI evaluate (baseline)", cli),
        ("import_engine_data --create", imported),
        ("evaluate_study --out", evaluated),
    ):
        print(f"{label:<40}{seconds:>10.1f}{rss:>14.0f}")
    print(f"import: {1000 * imported[0] / n:.3f} ms a participant")
    print(f"evaluate_study / CLI: {evaluated[0] / cli[0]:.2f}x")
    print(f"evaluation.json identical: {same}")
    print(f"load: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}")


if __name__ == "__main__":
    main()
