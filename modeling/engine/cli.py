"""Command line of the engine: evaluate two CSVs, plan a study's size, simulate one, or benchmark."""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from .evaluation import DEFAULT_EPSILON, TrainingSet, evaluate
from .fsm import FSM_VARIANTS
from .inputs import InputError
from .io import (
    read_cues,
    read_forms,
    read_linguistic,
    read_responses,
    write_cues,
    write_engine_csvs,
    write_outputs,
    write_plan,
)
from .multimodal import MULTIMODAL_MODELS
from .plan import (
    CROWD_MODELS,
    DEFAULT_GRID,
    DEFAULT_PAIR,
    DEFAULT_POWER,
    DEFAULT_REPLICATES,
    DEFAULT_SIGNIFICANCE,
    MAX_PARTICIPANTS_PER_CELL,
)
from .sample import small_sample_warnings
from .statuses import Q1_ONLY_OPTIONS

EXIT_BAD_INPUT = 2
MAX_PROBLEMS_SHOWN = 200
# Every numeric option is bounded, so that a slip of the keyboard is refused at once rather
# than asking for memory no machine has (a 10**14-resample bootstrap) or running for years.
MAX_SEED = 2**32 - 1
MAX_BOOTSTRAP = 100_000
MAX_SMOOTHING = 1_000_000.0
MAX_REPLICATES = 10_000
MAX_GRID_SIZES = 50
MAX_REPEATS = 100
MAX_SIMULATED = 1_000  # monologues, utterances per monologue, objects, annotators
MAX_PARTICIPANTS = 1_000_000
MAX_BENCH_PARTICIPANTS = 10_000_000
# Rows of a simulated responses.csv: participants x monologues x utterances.
MAX_SIMULATED_ANSWERS = 100_000_000


def _whole(low: int, high: int):
    """Return an argparse type that reads a whole number from low to high."""

    def read(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or not low <= value <= high:
            raise argparse.ArgumentTypeError(
                f"must be a whole number from {low} to {high}, not {text!r}"
            )
        return value

    return read


def _number(low: float, high: float):
    """Return an argparse type that reads a finite number from low to high."""

    def read(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = None
        # NaN compares false with everything, so it fails the range test too.
        if value is None or not low <= value <= high:
            raise argparse.ArgumentTypeError(
                f"must be a number from {low:g} to {high:g}, not {text!r}"
            )
        return value

    return read


SEED = _whole(0, MAX_SEED)
SHARE = _number(0.0, 1.0)
SIMULATED = _whole(1, MAX_SIMULATED)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m modeling.engine",
        description="Train and evaluate the Cognitive Status Filter (docs/design.md, protocol version 2).",
    )
    commands = parser.add_subparsers(dest="command", required=True)

    ev = commands.add_parser("evaluate", help="evaluate linguistic.csv + responses.csv")
    ev.add_argument("--linguistic", required=True, help="linguistic.csv")
    ev.add_argument("--responses", required=True, help="responses.csv")
    ev.add_argument("--out", required=True, help="output folder")
    ev.add_argument("--seed", type=SEED, default=0, help="random baseline and bootstrap seed")
    ev.add_argument(
        "--alpha",
        type=_number(0.0, MAX_SMOOTHING),
        default=0.0,
        help="additive smoothing of the table",
    )
    ev.add_argument("--fsm", choices=FSM_VARIANTS, default="W", help="FSM variant")
    ev.add_argument("--q1-only", choices=Q1_ONLY_OPTIONS, default="in_focus")
    ev.add_argument(
        "--bootstrap",
        type=_whole(0, MAX_BOOTSTRAP),
        default=1000,
        help="bootstrap resamples (0: none)",
    )
    # Log-loss clips probabilities to [epsilon, 1 - epsilon]: beyond 0.5 the two cross.
    ev.add_argument(
        "--epsilon", type=_number(0.0, 0.5), default=DEFAULT_EPSILON, help="log-loss smoothing"
    )
    ev.add_argument(
        "--ml-alpha",
        type=_number(0.0, MAX_SMOOTHING),
        default=0.0,
        help="smoothing beta of csf_ml (0: max. likelihood)",
    )
    ev.add_argument(
        "--target-per-cell",
        type=int,
        metavar="N",
        help="participants per monologue x prefix cell the study aimed for (report.md warns below)",
    )
    ev.add_argument(
        "--forms",
        metavar="CSV",
        help="forms.csv: the counted referring expressions (adds the form models, protocol 3)",
    )
    ev.add_argument(
        "--cues",
        metavar="CSV",
        help="cues.csv: gaze and gesture per step and object (adds the multimodal models, "
        "protocol 3)",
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

    plan = commands.add_parser(
        "plan", help="power of the exact McNemar test by participants per cell, simulated"
    )
    plan.add_argument("--linguistic", help="a pilot's linguistic.csv (with --responses)")
    plan.add_argument("--responses", help="a pilot's responses.csv (with --linguistic)")
    plan.add_argument("--from-evaluation", help="a pilot's evaluation.json")
    plan.add_argument("--out", required=True, help="output folder")
    plan.add_argument(
        "--grid",
        type=_grid,
        default=DEFAULT_GRID,
        help="participants per cell, comma-separated (default %(default)s)",
    )
    # The bound keeps memory in check; the plan's own check (check_plan_parameters) refuses 0
    # replicates and a power or significance outside (0, 1) with its reasons, as the API does.
    plan.add_argument("--replicates", type=_whole(0, MAX_REPLICATES), default=DEFAULT_REPLICATES)
    plan.add_argument(
        "--pair", type=_pair, default=DEFAULT_PAIR, help="models a:b (default csf_uniform:fsm)"
    )
    plan.add_argument("--power", type=float, default=DEFAULT_POWER, help="target power")
    plan.add_argument("--significance", type=float, default=DEFAULT_SIGNIFICANCE)
    plan.add_argument("--seed", type=SEED, default=0)
    plan.add_argument(
        "--crowd",
        choices=CROWD_MODELS,
        default="shares",
        help="a pilot's crowd: its cells' answer shares, or its fitted filter",
    )
    plan.add_argument("--noise", type=SHARE, default=0.1, help="uniform answers of a filter crowd")
    plan.add_argument(
        "--repeat-monologues",
        type=_whole(1, MAX_REPEATS),
        default=1,
        help="use every monologue this many times",
    )
    plan.add_argument("--monologues", type=SIMULATED, default=4, help="simulator: monologues")
    plan.add_argument("--utterances", type=SIMULATED, default=4, help="simulator: utterances each")
    plan.add_argument("--objects", type=SIMULATED, default=8, help="simulator: objects")
    plan.add_argument(
        "--cues",
        action="store_true",
        help="simulator: draw gaze and gestures (to plan e.g. --pair csf_mm_ml:csf_ml)",
    )
    plan.add_argument(
        "--cue-strength",
        type=SHARE,
        default=0.5,
        help="simulator: how strongly the crowd reacts to cues, 0 to 1 (default %(default)s)",
    )

    sim = commands.add_parser("simulate", help="write a simulated linguistic.csv + responses.csv")
    sim.add_argument("--out", required=True, help="output folder")
    sim.add_argument("--seed", type=SEED, default=0)
    sim.add_argument("--participants", type=_whole(1, MAX_PARTICIPANTS), default=158)
    sim.add_argument("--monologues", type=SIMULATED, default=4)
    sim.add_argument("--utterances", type=SIMULATED, default=4, help="utterances per monologue")
    sim.add_argument("--objects", type=SIMULATED, default=8)
    sim.add_argument("--annotators", type=SIMULATED, default=3)
    sim.add_argument("--noise", type=SHARE, default=0.1, help="share of random crowd answers")
    sim.add_argument("--annotator-noise", type=SHARE, default=0.1)
    sim.add_argument("--attention-fail-rate", type=SHARE, default=0.0125)
    sim.add_argument(
        "--cues", action="store_true", help="draw gaze and gestures too and write cues.csv"
    )
    sim.add_argument(
        "--cue-strength",
        type=SHARE,
        default=0.0,
        help="how strongly the crowd reacts to cues, 0 (ignores them) to 1 (with --cues)",
    )

    bench = commands.add_parser("bench", help="print the benchmark figures")
    bench.add_argument(
        "--participants",
        type=_whole(1, MAX_BENCH_PARTICIPANTS),
        default=1_000_000,
        help="participants of the large study",
    )
    bench.add_argument("--skip-naive", action="store_true", help="skip the naive comparison")
    return parser


def _grid(text: str) -> tuple[int, ...]:
    try:
        grid = tuple(int(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"not whole numbers separated by commas: {text!r}"
        ) from None
    # The sizes themselves are checked by check_plan_parameters, their number here.
    if len(grid) > MAX_GRID_SIZES:
        raise argparse.ArgumentTypeError(f"at most {MAX_GRID_SIZES} sizes, not {len(grid)}")
    return grid


def _pair(text: str) -> tuple[str, ...]:
    return tuple(text.split(":"))


def _report_problems(problems: Sequence[str]) -> int:
    for line in problems[:MAX_PROBLEMS_SHOWN]:
        print(line, file=sys.stderr)
    if len(problems) > MAX_PROBLEMS_SHOWN:
        print(f"... and {len(problems) - MAX_PROBLEMS_SHOWN} more problems", file=sys.stderr)
    return EXIT_BAD_INPUT


def _unwritable(error: OSError, out: str) -> int:
    """Report on one line that the output folder out cannot be written; return the status."""
    where = "" if error.filename in (None, out) else f" {error.filename}"
    reason = error.strerror or error
    print(f"error: --out {out}: cannot write{where} ({reason})", file=sys.stderr)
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
    forms = None
    if args.forms is not None:
        try:
            forms = read_forms(args.forms)
        except InputError as error:
            problems += error.problems
    cues = None
    if args.cues is not None:
        try:
            cues = read_cues(args.cues)
        except InputError as error:
            problems += error.problems
    if args.target_per_cell is not None and args.target_per_cell < 1:
        problems.append(f"--target-per-cell must be at least 1, not {args.target_per_cell}")
    elif args.target_per_cell is not None and args.target_per_cell > MAX_PARTICIPANTS_PER_CELL:
        problems.append(
            f"--target-per-cell must be at most {MAX_PARTICIPANTS_PER_CELL}, "
            f"not {args.target_per_cell}"
        )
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
            forms=forms,
            forms_source=args.forms or "forms.csv",
            cues=cues,
            cues_source=args.cues or "cues.csv",
        )
    except InputError as error:
        return _report_problems(error.problems)
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        write_outputs(evaluation, args.out, target_per_cell=args.target_per_cell)
    except OSError as error:
        return _unwritable(error, args.out)
    print(evaluation.summary(args.target_per_cell).as_text())
    for warning in small_sample_warnings(evaluation, args.target_per_cell):
        print(f"Small sample: {warning}")
    return 0


def _read_evaluation(path: str) -> tuple[dict | None, list[str]]:
    try:
        with open(path, encoding="utf-8") as handle:
            return json.load(handle), []
    except OSError as error:
        return None, [f"{path}: cannot read ({error.strerror})"]
    except UnicodeDecodeError:
        return None, [f"{path}: not UTF-8 text"]
    except json.JSONDecodeError as error:
        return None, [f"{path}:{error.lineno}: not valid JSON ({error.msg})"]


def _plan_design(args: argparse.Namespace) -> tuple:
    """Return the design args name (pilot or simulator) and the problems of making it."""
    from .plan import design_from_evaluation, design_from_inputs, design_from_simulator

    pilot_csvs = args.linguistic is not None or args.responses is not None
    if pilot_csvs and args.from_evaluation is not None:
        return None, ["error: give --linguistic/--responses or --from-evaluation, not both"]
    if pilot_csvs and (args.linguistic is None or args.responses is None):
        return None, ["error: --linguistic and --responses go together"]
    try:
        if pilot_csvs:
            problems = []
            linguistic, responses = _read_pair(args.linguistic, args.responses, problems)
            if problems:
                return None, problems
            design = design_from_inputs(
                linguistic,
                responses,
                crowd=args.crowd,
                noise=args.noise,
                linguistic_source=args.linguistic,
                responses_source=args.responses,
            )
        elif args.from_evaluation is not None:
            evaluation, problems = _read_evaluation(args.from_evaluation)
            if problems:
                return None, problems
            try:
                design = design_from_evaluation(evaluation, crowd=args.crowd, noise=args.noise)
            except (ValueError, AttributeError) as error:
                return None, [f"{args.from_evaluation}: {error}"]
        else:
            design = design_from_simulator(
                n_monologues=args.monologues,
                n_utterances=args.utterances,
                n_objects=args.objects,
                noise=args.noise,
                seed=args.seed,
                cues=args.cues,
                cue_strength=args.cue_strength,
            )
        return design.repeated(args.repeat_monologues), []
    except InputError as error:
        return None, error.problems
    except ValueError as error:
        return None, [f"error: {error}"]


def _plan(args: argparse.Namespace) -> int:
    from .plan import check_plan_parameters, plan_power

    options = {
        "grid": args.grid,
        "replicates": args.replicates,
        "pair": args.pair,
        "significance": args.significance,
        "power": args.power,
        "seed": args.seed,
    }
    problems = check_plan_parameters(**options)
    if problems:
        return _report_problems([f"error: {p}" for p in problems])
    design, problems = _plan_design(args)
    if problems:
        return _report_problems(problems)
    if design.p_c is None and any(m in MULTIMODAL_MODELS for m in args.pair):
        return _report_problems(
            [f"error: --pair {':'.join(args.pair)}: the multimodal models need cues (--cues)"]
        )
    plan = plan_power(design, **options)
    try:
        paths = write_plan(plan.to_dict(), plan.curve_frame(), args.out)
    except OSError as error:
        return _unwritable(error, args.out)
    for path in paths:
        print(path)
    print(plan.answer)
    return 0


def _simulate(args: argparse.Namespace) -> int:
    from .simulate import simulate_study

    answers = args.participants * args.monologues * args.utterances
    if answers > MAX_SIMULATED_ANSWERS:
        return _report_problems(
            [
                f"error: --participants x --monologues x --utterances is {answers:,} answers; "
                f"at most {MAX_SIMULATED_ANSWERS:,} are simulated"
            ]
        )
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
        cues=args.cues,
        cue_strength=args.cue_strength,
    )
    try:
        paths = write_engine_csvs(study.linguistic, study.responses, args.out)
        if study.cues is not None:
            paths.append(write_cues(study.cues, args.out))
    except OSError as error:
        return _unwritable(error, args.out)
    for path in paths:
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
    if args.command == "plan":
        return _plan(args)
    if args.command == "simulate":
        return _simulate(args)
    return _bench(args)
