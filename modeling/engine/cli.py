"""Command line of the engine: evaluate two CSVs, simulate a study, or run the benchmark."""

from __future__ import annotations

import argparse
import hashlib
import sys
from collections.abc import Sequence
from pathlib import Path

from .evaluation import DEFAULT_EPSILON, TrainingSet, evaluate
from .fsm import FSM_VARIANTS
from .inputs import InputError
from .io import read_linguistic, read_responses, write_engine_csvs, write_outputs
from .report import format_accuracy_table
from .statuses import Q1_ONLY_OPTIONS

EXIT_BAD_INPUT = 2
MAX_PROBLEMS_SHOWN = 200


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m modeling.engine",
        description="Train and evaluate the Cognitive Status Filter (DESIGN.md protocol v2).",
    )
    commands = parser.add_subparsers(dest="command", required=True)

    ev = commands.add_parser("evaluate", help="evaluate linguistic.csv + responses.csv")
    ev.add_argument("--linguistic", required=True, help="linguistic.csv")
    ev.add_argument("--responses", required=True, help="responses.csv")
    ev.add_argument("--out", required=True, help="output folder")
    ev.add_argument("--seed", type=int, default=0, help="random baseline and bootstrap seed")
    ev.add_argument("--alpha", type=float, default=0.0, help="additive smoothing of the table")
    ev.add_argument("--fsm", choices=FSM_VARIANTS, default="W", help="FSM variant")
    ev.add_argument("--q1-only", choices=Q1_ONLY_OPTIONS, default="in_focus")
    ev.add_argument("--bootstrap", type=int, default=1000, help="bootstrap resamples (0: none)")
    ev.add_argument("--epsilon", type=float, default=DEFAULT_EPSILON, help="log-loss smoothing")
    ev.add_argument(
        "--ml-alpha", type=float, default=0.0, help="smoothing beta of csf_ml (0: max. likelihood)"
    )
    ev.add_argument(
        "--train-linguistic",
        action="append",
        default=[],
        metavar="CSV",
        help="linguistic.csv of a study to train on (repeat with --train-responses, in pairs)",
    )
    ev.add_argument(
        "--train-responses",
        action="append",
        default=[],
        metavar="CSV",
        help="responses.csv of the same training study",
    )

    sim = commands.add_parser("simulate", help="write a simulated linguistic.csv + responses.csv")
    sim.add_argument("--out", required=True, help="output folder")
    sim.add_argument("--seed", type=int, default=0)
    sim.add_argument("--participants", type=int, default=158)
    sim.add_argument("--monologues", type=int, default=4)
    sim.add_argument("--utterances", type=int, default=4, help="utterances per monologue")
    sim.add_argument("--objects", type=int, default=8)
    sim.add_argument("--annotators", type=int, default=3)
    sim.add_argument("--noise", type=float, default=0.1, help="share of random crowd answers")
    sim.add_argument("--annotator-noise", type=float, default=0.1)
    sim.add_argument("--attention-fail-rate", type=float, default=0.0125)

    bench = commands.add_parser("bench", help="print the benchmark figures")
    bench.add_argument(
        "--participants", type=int, default=1_000_000, help="participants of the large study"
    )
    bench.add_argument("--skip-naive", action="store_true", help="skip the naive comparison")
    return parser


def _report_problems(problems: Sequence[str]) -> int:
    for line in problems[:MAX_PROBLEMS_SHOWN]:
        print(line, file=sys.stderr)
    if len(problems) > MAX_PROBLEMS_SHOWN:
        print(f"... and {len(problems) - MAX_PROBLEMS_SHOWN} more problems", file=sys.stderr)
    return EXIT_BAD_INPUT


def file_sha256(path: str | Path) -> str:
    """Return the SHA-256 of a file's bytes as hex."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def training_fingerprint(linguistic_sha256: str, responses_sha256: str) -> str:
    """Return a training set's fingerprint: SHA-256 of its two files' SHA-256s, in that order."""
    return hashlib.sha256(f"{linguistic_sha256}\n{responses_sha256}\n".encode()).hexdigest()


def _read_pair(linguistic_path: str, responses_path: str, problems: list[str]):
    """Return the two frames (or None each) read from a pair of files, adding their problems."""
    frames = []
    for reader, path in ((read_linguistic, linguistic_path), (read_responses, responses_path)):
        try:
            frame = reader(path)
        except InputError as error:
            problems += error.problems
            frames.append(None)
            continue
        frame.attrs["source"] = str(path)
        frames.append(frame)
    return frames


def _training_sets(args: argparse.Namespace, problems: list[str]) -> list[TrainingSet]:
    """Return the training sets named on the command line, adding their problems."""
    pairs = list(zip(args.train_linguistic, args.train_responses, strict=False))
    if len(args.train_linguistic) != len(args.train_responses):
        problems.append(
            "error: --train-linguistic and --train-responses must be given in pairs "
            f"({len(args.train_linguistic)} and {len(args.train_responses)} given)"
        )
        return []
    sets = []
    for linguistic_path, responses_path in pairs:
        linguistic, responses = _read_pair(linguistic_path, responses_path, problems)
        if linguistic is None or responses is None:
            continue
        l_sha, r_sha = file_sha256(linguistic_path), file_sha256(responses_path)
        sets.append(
            TrainingSet(
                linguistic=linguistic,
                responses=responses,
                name=f"{linguistic_path} + {responses_path}",
                fingerprint=training_fingerprint(l_sha, r_sha),
                linguistic_sha256=l_sha,
                responses_sha256=r_sha,
            )
        )
    return sets


def _evaluate(args: argparse.Namespace) -> int:
    problems: list[str] = []
    linguistic, responses = _read_pair(args.linguistic, args.responses, problems)
    train = _training_sets(args, problems)
    if problems:
        return _report_problems(problems)
    try:
        evaluation = evaluate(
            linguistic,
            responses,
            seed=args.seed,
            alpha=args.alpha,
            fsm=args.fsm,
            q1_only=args.q1_only,
            bootstrap=args.bootstrap,
            epsilon=args.epsilon,
            ml_alpha=args.ml_alpha,
            train=train,
            linguistic_source=args.linguistic,
            responses_source=args.responses,
        )
    except InputError as error:
        return _report_problems(error.problems)
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    write_outputs(evaluation, args.out)
    print(format_accuracy_table(evaluation))
    return 0


def _simulate(args: argparse.Namespace) -> int:
    from .simulate import simulate_study

    study = simulate_study(
        n_monologues=args.monologues,
        n_utterances=args.utterances,
        n_objects=args.objects,
        n_annotators=args.annotators,
        n_participants=args.participants,
        noise=args.noise,
        annotator_noise=args.annotator_noise,
        attention_fail_rate=args.attention_fail_rate,
        seed=args.seed,
    )
    for path in write_engine_csvs(study.linguistic, study.responses, args.out):
        print(path)
    return 0


def _bench(args: argparse.Namespace) -> int:
    from .bench import run_benchmark

    run_benchmark(large_participants=args.participants, naive=not args.skip_naive)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line and return its exit status."""
    args = _parser().parse_args(argv)
    if args.command == "evaluate":
        return _evaluate(args)
    if args.command == "simulate":
        return _simulate(args)
    return _bench(args)
