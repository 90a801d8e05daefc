"""Write operations of modeling: model runs, plans, and engine data sets exported from a study."""

import hashlib
import math
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd
from django.contrib.auth.models import AbstractBaseUser
from django.db import IntegrityError, transaction

from modeling import selectors
from modeling.engine.cli import training_fingerprint
from modeling.engine.evaluation import PROTOCOL_VERSION, TrainingSet, evaluate
from modeling.engine.fsm import FSM_VARIANTS
from modeling.engine.inputs import InputError
from modeling.engine.io import read_linguistic, read_responses, write_engine_csvs, write_outputs
from modeling.engine.plan import (
    check_plan_parameters,
    design_from_evaluation,
    design_from_simulator,
    plan_power,
)
from modeling.engine.statuses import Q1_ONLY_OPTIONS
from modeling.models import ModelRun, StudyPlan
from modeling.provenance import computed_with
from studies.models import Study

SOURCES = tuple(ModelRun.Source.values)
MAX_BOOTSTRAP = 20_000
MAX_SEED = 2**32 - 1
LINGUISTIC_NAME = "linguistic.csv"
RESPONSES_NAME = "responses.csv"


class ModelingError(Exception):
    """A run or import that cannot be done; ``problems`` holds one line per fault."""

    def __init__(self, problems: list[str]):
        super().__init__("\n".join(problems))
        self.problems = list(problems)


def run_parameters_check(
    *,
    alpha: Any,
    fsm: Any,
    q1_only: Any,
    seed: Any,
    source: Any,
    bootstrap: Any,
    ml_alpha: Any = 0.0,
) -> dict:
    """Return the run parameters normalised, or raise ModelingError naming each bad one."""
    problems = []
    numbers = {}
    for name, value in (("alpha", alpha), ("ml_alpha", ml_alpha)):
        try:
            numbers[name] = float(value)
            if not math.isfinite(numbers[name]) or numbers[name] < 0:
                raise ValueError
        except (TypeError, ValueError):
            problems.append(f"{name} must be a number ≥ 0, not {value!r}.")
    if fsm not in FSM_VARIANTS:
        problems.append(f"fsm must be one of {', '.join(FSM_VARIANTS)}, not {fsm!r}.")
    if q1_only not in Q1_ONLY_OPTIONS:
        problems.append(f"q1_only must be one of {', '.join(Q1_ONLY_OPTIONS)}, not {q1_only!r}.")
    if source not in SOURCES:
        problems.append(f"source must be one of {', '.join(SOURCES)}, not {source!r}.")
    for name, value, top in (("seed", seed, MAX_SEED), ("bootstrap", bootstrap, MAX_BOOTSTRAP)):
        if isinstance(value, bool) or not _is_whole(value) or not 0 <= int(value) <= top:
            problems.append(f"{name} must be a whole number from 0 to {top}, not {value!r}.")
    if problems:
        raise ModelingError(problems)
    return {
        "alpha": numbers["alpha"],
        "fsm": fsm,
        "q1_only": q1_only,
        "seed": int(seed),
        "source": source,
        "bootstrap": int(bootstrap),
        "ml_alpha": numbers["ml_alpha"],
    }


def training_check(*, study: Study, train_on: Any, train_studies: Any) -> list[Study]:
    """Return the studies to train on in slug order, or raise ModelingError naming each fault."""
    if train_on not in ModelRun.TrainOn.values:
        choices = ", ".join(ModelRun.TrainOn.values)
        raise ModelingError([f"train_on must be one of {choices}, not {train_on!r}."])
    studies = sorted({s.pk: s for s in train_studies or ()}.values(), key=lambda s: s.slug)
    if train_on == ModelRun.TrainOn.THIS:
        if studies:
            raise ModelingError(
                ["Other studies are only trained on with train_on 'other' or 'both'."]
            )
        return []
    if not studies:
        raise ModelingError(["Choose at least one other study to train on."])
    if any(s.pk == study.pk for s in studies):
        raise ModelingError(
            [f"Study {study.slug} cannot be trained on as another study: it is the test study."]
        )
    return studies


def _is_whole(value: Any) -> bool:
    try:
        return float(value) == int(float(value))
    except (TypeError, ValueError, OverflowError):
        return False


def engine_data_export(*, study: Study, directory: Path, source: str = "gold") -> list[Path]:
    """Write the study's linguistic.csv and responses.csv into directory with the engine's writer."""
    if source not in SOURCES:
        raise ModelingError([f"source must be one of {', '.join(SOURCES)}, not {source!r}."])
    linguistic, responses = selectors.engine_tables(study=study, source=source)
    return write_engine_csvs(linguistic, responses, directory)


def data_fingerprint(linguistic_csv: bytes, responses_csv: bytes) -> str:
    """Return the sha256 of the two engine CSVs (each length-prefixed, so their split counts)."""
    digest = hashlib.sha256()
    for data in (linguistic_csv, responses_csv):
        digest.update(f"{len(data)}\n".encode())
        digest.update(data)
    return digest.hexdigest()


def _no_data_problems(
    linguistic: pd.DataFrame, responses: pd.DataFrame, *, name: str = "The study"
) -> list[str]:
    problems = []
    if len(linguistic) == 0:
        problems.append(
            f"{name} has no linguistic statuses yet: no annotator has submitted a monologue "
            "and nothing is adjudicated."
        )
    if len(responses) == 0:
        problems.append(f"{name} has no survey responses yet.")
    return problems


def _training_data(*, studies: list[Study], source: str, folder: Path) -> list[dict]:
    """Write each training study's engine CSVs under folder and return their records.

    Each record holds what the run keeps in trained_on (study, title and the fingerprints the
    command line gives the same files) and the paths the engine reads.
    """
    records, problems = [], []
    for other in studies:
        linguistic, responses = selectors.engine_tables(study=other, source=source)
        found = _no_data_problems(
            linguistic, responses, name=f"Study {other.slug}, chosen to train on,"
        )
        if found:
            problems += found
            continue
        ling_path, resp_path = write_engine_csvs(linguistic, responses, folder / other.slug)
        records.append(
            {
                "study": other.slug,
                "title": other.title,
                **training_fingerprints(ling_path.read_bytes(), resp_path.read_bytes()),
                "paths": (ling_path, resp_path),
            }
        )
    if problems:
        raise ModelingError(problems)
    return records


def training_fingerprints(linguistic_csv: bytes, responses_csv: bytes) -> dict[str, str]:
    """Return a training set's fingerprints as the engine's command line computes them."""
    linguistic_sha256 = hashlib.sha256(linguistic_csv).hexdigest()
    responses_sha256 = hashlib.sha256(responses_csv).hexdigest()
    return {
        "fingerprint": training_fingerprint(linguistic_sha256, responses_sha256),
        "linguistic_sha256": linguistic_sha256,
        "responses_sha256": responses_sha256,
    }


def model_run_create(
    *,
    study: Study,
    user: AbstractBaseUser | None = None,
    alpha: float = 0.0,
    fsm: str = "W",
    q1_only: str = "in_focus",
    seed: int = 0,
    source: str = "gold",
    bootstrap: int = 1000,
    ml_alpha: float = 0.0,
    train_on: str = "this",
    train_studies: Sequence[Study] = (),
    out_dir: Path | None = None,
) -> ModelRun:
    """Train and evaluate the study's CSF on its current data, or return the identical earlier run.

    The run is computed from the two CSVs exactly as the engine's writer writes them, so it
    equals ``python -m modeling.engine evaluate`` on the study's export (with train_on "other"
    or "both", with the training studies' exports as ``--train-linguistic/--train-responses``).
    Invalid data gives a failed run holding the engine's problems; a study without data, or a
    training study without data, raises ModelingError. With out_dir, the engine's output files
    of a finished run are written there as well.
    """
    parameters = run_parameters_check(
        alpha=alpha,
        fsm=fsm,
        q1_only=q1_only,
        seed=seed,
        source=source,
        bootstrap=bootstrap,
        ml_alpha=ml_alpha,
    )
    others = training_check(study=study, train_on=train_on, train_studies=train_studies)
    linguistic, responses = selectors.engine_tables(study=study, source=parameters["source"])
    problems = _no_data_problems(linguistic, responses)
    if problems:
        raise ModelingError(problems)
    with tempfile.TemporaryDirectory(prefix="givenness-run-") as temporary:
        folder = Path(temporary)
        training = _training_data(
            studies=others, source=parameters["source"], folder=folder / "train"
        )
        ling_path, resp_path = write_engine_csvs(linguistic, responses, folder)
        fingerprint = data_fingerprint(ling_path.read_bytes(), resp_path.read_bytes())
        trained_on = [{k: v for k, v in r.items() if k != "paths"} for r in training]
        training_fields = {
            "train_on": train_on,
            "train_fingerprint": _train_fingerprint(trained_on),
            "protocol": PROTOCOL_VERSION,
        }
        existing = selectors.model_run_find(
            study=study, fingerprint=fingerprint, parameters=parameters | training_fields
        )
        if existing is None:
            existing = _model_run_compute(
                study=study,
                user=user,
                parameters=parameters,
                training_fields=training_fields | {"trained_on": trained_on},
                training=training,
                fingerprint=fingerprint,
                folder=folder,
            )
    if out_dir is not None and existing.is_finished:
        write_outputs(existing.evaluation, out_dir)
    return existing


def _train_fingerprint(trained_on: list[dict]) -> str:
    """Return the sha256 naming the training sets in order, or '' for none."""
    if not trained_on:
        return ""
    joined = "\n".join(f"{entry['study']} {entry['fingerprint']}" for entry in trained_on)
    return hashlib.sha256(joined.encode()).hexdigest()


def _model_run_compute(
    *,
    study: Study,
    user: AbstractBaseUser | None,
    parameters: dict,
    training_fields: dict,
    training: list[dict],
    fingerprint: str,
    folder: Path,
) -> ModelRun:
    """Evaluate the CSVs in folder and store the run (or the one a concurrent request stored)."""
    started = time.perf_counter()
    fields: dict[str, Any] = {}
    try:
        train = [
            TrainingSet(
                linguistic=read_linguistic(record["paths"][0]),
                responses=read_responses(record["paths"][1]),
                name=record["study"],
                fingerprint=record["fingerprint"],
                linguistic_sha256=record["linguistic_sha256"],
                responses_sha256=record["responses_sha256"],
            )
            for record in training
        ]
        evaluation = evaluate(
            read_linguistic(folder / LINGUISTIC_NAME),
            read_responses(folder / RESPONSES_NAME),
            seed=parameters["seed"],
            alpha=parameters["alpha"],
            fsm=parameters["fsm"],
            q1_only=parameters["q1_only"],
            bootstrap=parameters["bootstrap"],
            ml_alpha=parameters["ml_alpha"],
            train=train,
        )
    except InputError as error:
        prefix = f"{folder}/"
        fields = {
            "status": ModelRun.Status.FAILED,
            "error": "\n".join(p.replace(prefix, "") for p in error.problems),
        }
    else:
        # The engine's own writer gives evaluation.json its canonical bytes.
        out = folder / "out"
        write_outputs(evaluation, out)
        fields = {
            "status": ModelRun.Status.FINISHED,
            "evaluation_json": (out / "evaluation.json").read_text(encoding="utf-8"),
            "table": evaluation["table"],
            "object_slugs": selectors.study_object_slugs(study=study),
            "agreement": selectors.annotator_agreement(study=study),
            "counts": evaluation["counts"],
            "n_participants": evaluation["n_participants"],
            "n_excluded": evaluation["n_excluded"],
            "n_predictions": len(evaluation["predictions"]),
        }
    fields["duration_ms"] = round(1000 * (time.perf_counter() - started))
    fields["computed_with"] = computed_with()
    try:
        with transaction.atomic():
            return ModelRun.objects.create(
                study=study,
                created_by=user,
                fingerprint=fingerprint,
                **parameters,
                **training_fields,
                **fields,
            )
    except IntegrityError:
        found = selectors.model_run_find(
            study=study,
            fingerprint=fingerprint,
            parameters=parameters | {k: v for k, v in training_fields.items() if k != "trained_on"},
        )
        if found is None:
            raise
        return found


# --- The robot's observe call (stateless: computes, stores nothing) ------------------------


def engine_observe(
    *,
    run: ModelRun,
    beliefs: dict[str, Any] | None,
    utterance: dict[str, Any],
    prior: str = "uniform",
) -> dict[str, dict]:
    """Return beliefs, most probable status and licensed referring form after one utterance.

    Without beliefs every object the run was trained on starts at the prior; with beliefs only
    those objects (and any the utterance names) are tracked. Raises ModelingError naming each
    unknown object and each bad status or distribution.
    """
    from modeling.engine.filter import INFORMED_PRIOR, UNIFORM_PRIOR, CognitiveStatusFilter
    from modeling.engine.robot import CognitiveStatusEngine, linguistic_distribution

    objects = run.object_slugs
    known = set(objects)
    problems = []
    for where, mapping in (("beliefs", beliefs or {}), ("utterance", utterance)):
        for obj in mapping:
            if obj not in known:
                problems.append(
                    f"{where}: unknown object {obj!r} (run {run.pk} knows {', '.join(objects)})"
                )
    for obj, value in utterance.items():
        try:
            linguistic_distribution(value)
        except (ValueError, TypeError) as error:
            problems.append(f"utterance[{obj!r}]: {error}")
    estimator = CognitiveStatusFilter.from_table(
        run.table, prior=UNIFORM_PRIOR if prior == "uniform" else INFORMED_PRIOR
    )
    engine = CognitiveStatusEngine(estimator, objects if beliefs is None else ())
    try:
        engine.add_objects(beliefs or {})
    except (ValueError, TypeError):
        # One by one, to name every bad belief and not only the first.
        for obj, belief in beliefs.items():
            try:
                engine.add_objects({obj: belief})
            except (ValueError, TypeError) as error:
                problems.append(f"beliefs[{obj!r}]: {error}")
    if problems:
        raise ModelingError(problems)
    return {
        "beliefs": engine.observe(utterance),
        "status": engine.statuses(),
        "referring_form": engine.referring_forms(),
    }


PLAN_SOURCES = ("simulator", "run")
PLAN_DEFAULT_GRID = (2, 4, 8, 16, 32)
PLAN_DEFAULT_REPLICATES = 100
PLAN_MAX_REPLICATES = 400
PLAN_MAX_GRID_POINTS = 10
PLAN_MAX_PER_CELL = 200
# A plan runs inside the request: grid points x replicates bounds its time (about 5 ms each).
PLAN_MAX_SIMULATIONS = 2_000


def plan_parameters_check(
    *, run: ModelRun | None, grid: Any, replicates: Any, pair: Any, power: Any, seed: Any
) -> dict:
    """Return the plan parameters normalised, or raise ModelingError naming each bad one."""
    problems = []
    if run is not None and not run.is_finished:
        problems.append(f"Run #{run.pk} failed: a plan needs a finished run as its pilot.")
    try:
        grid = [int(n) for n in grid]
        if any(isinstance(n, bool) for n in grid):
            raise ValueError
    except (TypeError, ValueError):
        problems.append(f"grid must be whole numbers of participants per cell, not {grid!r}.")
        grid = None
    if grid is not None:
        if len(grid) > PLAN_MAX_GRID_POINTS:
            problems.append(f"grid may have at most {PLAN_MAX_GRID_POINTS} sizes, not {len(grid)}.")
        if grid and max(grid) > PLAN_MAX_PER_CELL:
            problems.append(
                f"grid sizes may be at most {PLAN_MAX_PER_CELL} participants per cell here; "
                "the command line plans larger studies."
            )
    if isinstance(replicates, bool) or not _is_whole(replicates):
        problems.append(f"replicates must be a whole number, not {replicates!r}.")
    else:
        replicates = int(replicates)
        if not 1 <= replicates <= PLAN_MAX_REPLICATES:
            problems.append(
                f"replicates must be from 1 to {PLAN_MAX_REPLICATES}, not {replicates}."
            )
        elif grid and len(grid) * replicates > PLAN_MAX_SIMULATIONS:
            problems.append(
                f"grid sizes times replicates must be at most {PLAN_MAX_SIMULATIONS} here, not "
                f"{len(grid) * replicates}; the command line plans without this bound."
            )
    if isinstance(seed, bool) or not _is_whole(seed) or not 0 <= int(seed) <= MAX_SEED:
        problems.append(f"seed must be a whole number from 0 to {MAX_SEED}, not {seed!r}.")
    if isinstance(pair, list | tuple) and "csf_ml" in pair:
        problems.append(
            "csf_ml refits every fold of every simulated study, too slow to plan here: use "
            "python -m modeling.engine plan --pair csf_ml:fsm."
        )
    if problems:
        raise ModelingError(problems)
    engine_problems = check_plan_parameters(
        grid=grid,
        replicates=replicates,
        pair=list(pair) if isinstance(pair, list | tuple) else [pair],
        significance=0.05,
        power=power,
        seed=int(seed),
    )
    if engine_problems:
        raise ModelingError([f"{p[0].upper()}{p[1:]}." for p in engine_problems])
    return {
        "source": "run" if run is not None else "simulator",
        "run": run.pk if run is not None else None,
        "grid": grid,
        "replicates": replicates,
        "pair": list(pair),
        "power": float(power),
        "significance": 0.05,
        "seed": int(seed),
    }


@transaction.atomic
def plan_create(
    *,
    study: Study,
    run: ModelRun | None = None,
    user: AbstractBaseUser | None = None,
    grid: Any = PLAN_DEFAULT_GRID,
    replicates: Any = PLAN_DEFAULT_REPLICATES,
    pair: Any = ("csf_uniform", "fsm"),
    power: Any = 0.8,
    seed: Any = 0,
    note: str = "",
) -> StudyPlan:
    """Simulate the power curve of a study from a pilot run (or the simulator) and store it.

    With a run, studies of the run's shape are drawn from its cells' answer shares; without,
    from the simulator's defaults (the paper's shape). Computed in the request for now, behind
    this one call so that a background task can take it over. ``note`` is shown with the plan.
    """
    if run is not None and run.study_id != study.pk:
        raise ModelingError([f"Run #{run.pk} is not a run of {study.slug}."])
    parameters = plan_parameters_check(
        run=run, grid=grid, replicates=replicates, pair=pair, power=power, seed=seed
    )
    started = time.perf_counter()
    try:
        if run is None:
            design = design_from_simulator(seed=parameters["seed"])
        else:
            design = design_from_evaluation(run.evaluation)
    except ValueError as error:
        raise ModelingError([f"Run #{run.pk} cannot be a pilot: {error}."]) from None
    plan = plan_power(
        design,
        grid=parameters["grid"],
        replicates=parameters["replicates"],
        pair=parameters["pair"],
        significance=parameters["significance"],
        power=parameters["power"],
        seed=parameters["seed"],
    )
    return StudyPlan.objects.create(
        study=study,
        run=run,
        parameters=parameters | ({"note": note} if note else {}),
        result=plan.to_dict(),
        duration_ms=round(1000 * (time.perf_counter() - started)),
        created_by=user,
    )
