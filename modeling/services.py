"""Write operations of modeling: model runs, plans, and engine data sets exported from a study."""

import hashlib
import logging
import math
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypedDict, Unpack

import pandas as pd
from django.contrib.auth.models import AbstractBaseUser
from django.db import IntegrityError, transaction
from django.utils import timezone
from django_tasks import task
from django_tasks.base import Task

from modeling import reports, selectors
from modeling.cue_data import CUES_NAME, run_cues
from modeling.cue_plans import (
    DEFAULT_CUE_STRENGTH,
    design_with_cues,
    evaluation_has_cues,
    pair_uses_cues,
)
from modeling.engine.cli import training_fingerprint
from modeling.engine.evaluation import (
    FORMS_PROTOCOL_VERSION,
    PROTOCOL_VERSION,
    TrainingSet,
    evaluate,
)
from modeling.engine.fsm import FSM_VARIANTS
from modeling.engine.inputs import InputError
from modeling.engine.io import (
    forms_csv,
    read_cues,
    read_forms,
    read_linguistic,
    read_responses,
    write_engine_csvs,
    write_outputs,
)
from modeling.engine.plan import (
    check_plan_parameters,
    design_from_evaluation,
    design_from_simulator,
    plan_power,
)
from modeling.engine.problems import Problems
from modeling.engine.statuses import Q1_ONLY_OPTIONS
from modeling.models import ModelRun, StudyPlan
from modeling.provenance import computed_with
from studies.computations import (
    STALLED_WHY,
    computation_claim,
    computation_heartbeat,
    progress_writer,
    stalled,
)
from studies.models import Study

SOURCES = tuple(ModelRun.Source.values)
MAX_BOOTSTRAP = 20_000
MAX_SEED = 2**32 - 1
LINGUISTIC_NAME = "linguistic.csv"
RESPONSES_NAME = "responses.csv"
FORMS_NAME = "forms.csv"
# The form models leave one monologue out: with counted expressions in fewer monologues a run
# goes without them (the engine would refuse its forms.csv).
FORMS_MIN_MONOLOGUES = 2

logger = logging.getLogger(__name__)


class ModelingError(Problems):
    """A run or import that cannot be done; ``problems`` holds one line per fault."""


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
    """Write the study's engine CSVs into directory with the engine's writers.

    linguistic.csv and responses.csv always; forms.csv when a run passes forms to the engine
    (counted expressions in at least two monologues) and cues.csv when the study has cues, so
    the folder evaluates as a run does.
    """
    if source not in SOURCES:
        raise ModelingError([f"source must be one of {', '.join(SOURCES)}, not {source!r}."])
    linguistic, responses = selectors.engine_tables(study=study, source=source)
    paths = write_engine_csvs(linguistic, responses, directory)
    forms = run_forms(study=study, source=source)
    if forms is not None:
        paths.append(Path(directory) / FORMS_NAME)
        paths[-1].write_text(forms, encoding="utf-8", newline="")
    cues = run_cues(study=study, linguistic=linguistic)
    if cues is not None:
        paths.append(Path(directory) / CUES_NAME)
        paths[-1].write_text(cues, encoding="utf-8", newline="")
    return paths


def forms_export(*, study: Study, source: str = "gold") -> str:
    """Return the study's forms.csv text, written by the engine's one writer."""
    if source not in SOURCES:
        raise ModelingError([f"source must be one of {', '.join(SOURCES)}, not {source!r}."])
    return forms_csv(selectors.forms_table(study=study, source=source))


def run_forms(*, study: Study, source: str) -> str | None:
    """Return the forms.csv a run of study passes to the engine, or None when it has too few."""
    forms = selectors.forms_table(study=study, source=source)
    if forms["monologue"].nunique() < FORMS_MIN_MONOLOGUES:
        return None
    return forms_csv(forms)


def data_fingerprint(
    linguistic_csv: bytes,
    responses_csv: bytes,
    forms_bytes: bytes | None = None,
    cues_bytes: bytes | None = None,
) -> str:
    """Return the sha256 of the engine CSVs (each length-prefixed, so their split counts).

    A run without forms has the fingerprint of its two CSVs alone, as before forms existed; a
    run's cues.csv comes after its name, so that it never reads as a forms.csv.
    """
    digest = hashlib.sha256()
    for data in (linguistic_csv, responses_csv, *(() if forms_bytes is None else (forms_bytes,))):
        digest.update(f"{len(data)}\n".encode())
        digest.update(data)
    if cues_bytes is not None:
        digest.update(f"{CUES_NAME} {len(cues_bytes)}\n".encode())
        digest.update(cues_bytes)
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


class RunRequest(TypedDict, total=False):
    """What a run may be asked for besides its study; what is left out takes _run_prepare's default."""

    alpha: float
    fsm: str
    q1_only: str
    seed: int
    source: str
    bootstrap: int
    ml_alpha: float
    train_on: str
    train_studies: Sequence[Study]


def _run_prepare(
    *,
    study: Study,
    alpha: Any = 0.0,
    fsm: Any = "W",
    q1_only: Any = "in_focus",
    seed: Any = 0,
    source: Any = "gold",
    bootstrap: Any = 1000,
    ml_alpha: Any = 0.0,
    train_on: Any = "this",
    train_studies: Sequence[Study] = (),
) -> dict:
    """Check a run's parameters and capture its data: the fields of its row, inputs included.

    The two CSVs (and each training study's) are kept exactly as the engine's writer writes
    them, so the run evaluates the data as it was now, whenever it is computed.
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
        ling_bytes, resp_bytes = ling_path.read_bytes(), resp_path.read_bytes()
        forms = run_forms(study=study, source=parameters["source"])
        cues = run_cues(study=study, linguistic=linguistic)
        inputs = {
            **({} if forms is None else {FORMS_NAME: forms}),
            **({} if cues is None else {CUES_NAME: cues}),
            LINGUISTIC_NAME: ling_bytes.decode("utf-8"),
            RESPONSES_NAME: resp_bytes.decode("utf-8"),
            "train": [
                {
                    "study": record["study"],
                    "fingerprint": record["fingerprint"],
                    "linguistic_sha256": record["linguistic_sha256"],
                    "responses_sha256": record["responses_sha256"],
                    LINGUISTIC_NAME: record["paths"][0].read_text(encoding="utf-8"),
                    RESPONSES_NAME: record["paths"][1].read_text(encoding="utf-8"),
                }
                for record in training
            ],
        }
    trained_on = [{k: v for k, v in r.items() if k != "paths"} for r in training]
    return {
        "parameters": parameters,
        "training_fields": {
            "train_on": train_on,
            "train_fingerprint": _train_fingerprint(trained_on),
            "protocol": PROTOCOL_VERSION
            if forms is None and cues is None
            else FORMS_PROTOCOL_VERSION,
        },
        "trained_on": trained_on,
        "fingerprint": data_fingerprint(
            ling_bytes,
            resp_bytes,
            None if forms is None else forms.encode("utf-8"),
            None if cues is None else cues.encode("utf-8"),
        ),
        "inputs": inputs,
    }


@transaction.atomic
def computations_stalled_fail() -> int:
    """Mark failed every run and plan left running by a worker that is gone (see stalled).

    A failed run is retried by the next request for it, as after any unexpected error.
    Returns how many rows were marked.
    """
    why = f"{STALLED_WHY} Start it again to retry."
    failed = ModelRun.Status.FAILED
    runs = ModelRun.objects.filter(stalled()).update(
        status=failed, error=f"The run {why}", error_unexpected=True
    )
    return runs + StudyPlan.objects.filter(stalled()).update(status=failed, error=f"The plan {why}")


def _run_find_or_queue(
    *, study: Study, user: AbstractBaseUser | None, prepared: dict
) -> tuple[ModelRun, bool]:
    """Return the identical run if there is one, else a new queued run; and whether it is new.

    A run that failed for a reason other than its data, or was left running by a worker that
    was killed, is queued again in place.
    """
    computations_stalled_fail()
    identity = prepared["parameters"] | prepared["training_fields"]
    fingerprint = prepared["fingerprint"]
    existing = selectors.model_run_find(study=study, fingerprint=fingerprint, parameters=identity)
    queued = {
        "status": ModelRun.Status.QUEUED,
        "error": "",
        "error_unexpected": False,
        "inputs": prepared["inputs"],
        "object_slugs": selectors.study_object_slugs(study=study),
        "agreement": selectors.annotator_agreement(study=study),
        "progress_stage": "",
        "progress_done": 0,
        "progress_total": 0,
        "progress_at": timezone.now(),
        "worker": "",
        "heartbeat_at": None,
    }
    if existing is not None:
        retried = ModelRun.objects.filter(
            pk=existing.pk, status=ModelRun.Status.FAILED, error_unexpected=True
        ).update(**queued)
        existing.refresh_from_db()
        return existing, bool(retried)
    try:
        with transaction.atomic():
            run = ModelRun.objects.create(
                study=study,
                created_by=user,
                fingerprint=fingerprint,
                trained_on=prepared["trained_on"],
                **identity,
                **queued,
            )
    except IntegrityError:
        # A concurrent request queued the same run first.
        found = selectors.model_run_find(study=study, fingerprint=fingerprint, parameters=identity)
        if found is None:
            raise
        return found, False
    return run, True


def model_run_create(
    *,
    study: Study,
    user: AbstractBaseUser | None = None,
    out_dir: Path | None = None,
    **request: Unpack[RunRequest],
) -> ModelRun:
    """Train and evaluate the study's CSF on its current data now, or return the identical run.

    The run is computed from the two CSVs exactly as the engine's writer writes them, so it
    equals ``python -m modeling.engine evaluate`` on the study's export (with train_on "other"
    or "both", with the training studies' exports as ``--train-linguistic/--train-responses``).
    Invalid data gives a failed run holding the engine's problems; a study without data, or a
    training study without data, raises ModelingError. With out_dir, the engine's output files
    of a finished run are written there as well. The same computation as a background run's,
    done in this process (the command line's way); an identical run that a worker is computing
    is returned as it is, still running.
    """
    prepared = _run_prepare(study=study, **request)
    run, new = _run_find_or_queue(study=study, user=user, prepared=prepared)
    if new or run.status == ModelRun.Status.QUEUED:
        # A run queued from the page that no worker has taken yet is computed here instead.
        run = model_run_execute(run_id=run.pk)
    if out_dir is not None and run.is_finished:
        write_outputs(run.evaluation, out_dir, selectors.target_per_cell(study=study))
    return run


def model_run_enqueue(
    *,
    study: Study,
    user: AbstractBaseUser | None = None,
    **request: Unpack[RunRequest],
) -> ModelRun:
    """Queue a run of the study's current data for a background worker, or return the identical run.

    Checks and captures the data as model_run_create does (the same problems are raised at
    once); the run is then computed by model_run_task. The task is queued in the transaction
    that stores the queued run, so a worker never sees one without the other.
    """
    prepared = _run_prepare(study=study, **request)
    with transaction.atomic():
        run, new = _run_find_or_queue(study=study, user=user, prepared=prepared)
        if new:
            _task_enqueue(model_run_task, run)
    run.refresh_from_db()
    return run


def _task_enqueue(queued_task: Task, row: ModelRun | StudyPlan) -> None:
    """Queue the task computing row and note its id on the row, in the caller's transaction."""
    result = queued_task.enqueue(row.pk)
    type(row).objects.filter(pk=row.pk).update(task_id=result.id)


@task()
def model_run_task(run_id: int) -> str:
    """Compute queued run run_id in a worker, then draw its report's figures; return its status."""
    run = model_run_execute(run_id=run_id)
    if run.is_finished:
        # Seconds of drawing, done here once rather than in the first request for the report's
        # figures or its download; the run is already shown as finished meanwhile. A figure
        # that cannot be drawn is left to its request, which shows why.
        try:
            reports.figures_draw(run)
        except Exception:
            logger.exception("Run #%s: drawing its report's figures failed", run_id)
    return run.status


def _train_fingerprint(trained_on: list[dict]) -> str:
    """Return the sha256 naming the training sets in order, or '' for none."""
    if not trained_on:
        return ""
    joined = "\n".join(f"{entry['study']} {entry['fingerprint']}" for entry in trained_on)
    return hashlib.sha256(joined.encode()).hexdigest()


def _unexpected(error: Exception, what: str) -> str:
    """Log an unexpected failure and return the plain message stored with the row."""
    logger.exception("%s stopped with an unexpected error", what)
    return (
        f"{what} stopped with an unexpected error ({type(error).__name__}: {error}); the "
        "server's log has the details. Start it again to retry."
    )


def model_run_execute(*, run_id: int) -> ModelRun:
    """Compute queued run run_id from the inputs it was queued with and store the outcome.

    Marks it running (a run another worker took, or one already done, is returned as it is),
    reports progress on the row while the engine works, then stores it finished or failed:
    with the engine's problems for bad data, with a plain message (and the traceback in the
    log) for anything unexpected.
    """
    if not computation_claim(ModelRun, run_id):
        return ModelRun.objects.get(pk=run_id)
    run = ModelRun.objects.get(pk=run_id)
    started = time.perf_counter()
    try:
        with (
            computation_heartbeat(ModelRun, run_id),
            tempfile.TemporaryDirectory(prefix="givenness-run-") as temporary,
        ):
            fields = _model_run_compute(
                run=run, folder=Path(temporary), progress=progress_writer(ModelRun, run_id)
            )
    except Exception as error:
        fields = {
            "status": ModelRun.Status.FAILED,
            "error": _unexpected(error, f"Run #{run_id}"),
            "error_unexpected": True,
        }
    fields |= {
        "duration_ms": round(1000 * (time.perf_counter() - started)),
        "computed_with": computed_with(),
        "inputs": None,
    }
    ModelRun.objects.filter(pk=run_id).update(**fields)
    run.refresh_from_db()
    return run


def _model_run_compute(
    *, run: ModelRun, folder: Path, progress: Callable[[int, int, str], None]
) -> dict[str, Any]:
    """Evaluate the run's stored inputs in folder; return the fields of its finished or failed row."""
    inputs = run.inputs
    train = []
    for record in inputs["train"]:
        paths = _write_inputs(record, folder / "train" / record["study"])
        train.append(
            TrainingSet(
                linguistic=read_linguistic(paths[0]),
                responses=read_responses(paths[1]),
                name=record["study"],
                fingerprint=record["fingerprint"],
                linguistic_sha256=record["linguistic_sha256"],
                responses_sha256=record["responses_sha256"],
            )
        )
    ling_path, resp_path = _write_inputs(inputs, folder)
    forms_path = None
    if FORMS_NAME in inputs:
        forms_path = folder / FORMS_NAME
        forms_path.write_bytes(inputs[FORMS_NAME].encode("utf-8"))
    cues_path = None
    if CUES_NAME in inputs:
        cues_path = folder / CUES_NAME
        cues_path.write_bytes(inputs[CUES_NAME].encode("utf-8"))
    parameters = run.parameters
    try:
        forms = None if forms_path is None else read_forms(forms_path)
        cues = None if cues_path is None else read_cues(cues_path)
        # Through the module attribute, which the test suite may replace by a memoised one.
        evaluation = evaluate(
            read_linguistic(ling_path),
            read_responses(resp_path),
            seed=parameters["seed"],
            alpha=parameters["alpha"],
            fsm=parameters["fsm"],
            q1_only=parameters["q1_only"],
            bootstrap=parameters["bootstrap"],
            ml_alpha=parameters["ml_alpha"],
            train=train,
            progress=progress,
            **({} if forms is None else {"forms": forms, "forms_source": FORMS_NAME}),
            **({} if cues is None else {"cues": cues, "cues_source": CUES_NAME}),
        )
    except InputError as error:
        prefix = f"{folder}/"
        return {
            "status": ModelRun.Status.FAILED,
            "error": "\n".join(p.replace(prefix, "") for p in error.problems),
        }
    # The engine's own writer gives evaluation.json its canonical bytes.
    out = folder / "out"
    write_outputs(evaluation, out)
    return {
        "status": ModelRun.Status.FINISHED,
        "evaluation_json": (out / "evaluation.json").read_text(encoding="utf-8"),
        "table": evaluation.table.tolist(),
        "counts": evaluation.counts.tolist(),
        "form_tree": None
        if evaluation.referring_forms is None
        else evaluation.referring_forms.tree,
        "table_mm": None if evaluation.table_mm is None else evaluation.table_mm.tolist(),
        "n_participants": evaluation.n_participants,
        "n_excluded": evaluation.n_excluded,
        "n_predictions": len(evaluation.predictions),
    }


def _write_inputs(inputs: dict, folder: Path) -> tuple[Path, Path]:
    """Write the two stored CSVs into folder byte for byte and return their paths."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = (folder / LINGUISTIC_NAME, folder / RESPONSES_NAME)
    for path in paths:
        path.write_bytes(inputs[path.name].encode("utf-8"))
    return paths


PLAN_SOURCES = ("simulator", "run")
PLAN_DEFAULT_GRID = (2, 4, 8, 16, 32)
PLAN_DEFAULT_REPLICATES = 100
PLAN_MAX_REPLICATES = 400
PLAN_MAX_GRID_POINTS = 10
PLAN_MAX_PER_CELL = 200
# Grid points x replicates bounds a plan's time in the worker: about 5 ms a simulated study,
# some 0.6 s with csf_ml (which refits every fold), so at most about 20 minutes.
PLAN_MAX_SIMULATIONS = 2_000


def plan_parameters_check(
    *,
    run: ModelRun | None,
    grid: Any,
    replicates: Any,
    pair: Any,
    power: Any,
    seed: Any,
    cue_strength: Any = DEFAULT_CUE_STRENGTH,
) -> dict:
    """Return the plan parameters normalised, or raise ModelingError naming each bad one.

    A pair with a model with cues is planned from a pilot run with cues, or from the simulator
    drawing cues and a crowd that reacts to them with cue_strength (0 to 1).
    """
    problems = []
    with_cues = isinstance(pair, list | tuple) and pair_uses_cues(pair)
    if (
        with_cues
        and run is not None
        and run.is_finished
        and not evaluation_has_cues(run.evaluation)
    ):
        problems.append(
            f"Run #{run.pk} was evaluated without cues: plan {' vs '.join(pair)} from a run of "
            "a study with cues, or from the simulator."
        )
    if (
        with_cues
        and run is None
        and (
            isinstance(cue_strength, bool)
            or not isinstance(cue_strength, int | float)
            or not 0 <= cue_strength <= 1
        )
    ):
        problems.append(f"cue strength must be a number from 0 to 1, not {cue_strength!r}.")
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
        # The simulator's crowd reacts to its cues this strongly (a pilot's crowd did already).
        **({"cue_strength": float(cue_strength)} if with_cues and run is None else {}),
    }


class PlanRequest(TypedDict, total=False):
    """What a plan may be asked for besides its study; what is left out takes _plan_queue's default."""

    run: ModelRun | None
    grid: Any
    replicates: Any
    pair: Any
    power: Any
    seed: Any
    cue_strength: Any
    note: str


def _plan_queue(
    *,
    study: Study,
    user: AbstractBaseUser | None,
    run: ModelRun | None = None,
    grid: Any = PLAN_DEFAULT_GRID,
    replicates: Any = PLAN_DEFAULT_REPLICATES,
    pair: Any = ("csf_uniform", "fsm"),
    power: Any = 0.8,
    seed: Any = 0,
    cue_strength: Any = DEFAULT_CUE_STRENGTH,
    note: str = "",
) -> StudyPlan:
    """Check a plan's parameters and store it queued (and fail the plans no worker will finish)."""
    computations_stalled_fail()
    if run is not None and run.study_id != study.pk:
        raise ModelingError([f"Run #{run.pk} is not a run of {study.slug}."])
    parameters = plan_parameters_check(
        run=run,
        grid=grid,
        replicates=replicates,
        pair=pair,
        power=power,
        seed=seed,
        cue_strength=cue_strength,
    )
    if run is not None:
        try:
            design_from_evaluation(run.evaluation)
        except ValueError as error:
            raise ModelingError([f"Run #{run.pk} cannot be a pilot: {error}."]) from None
    return StudyPlan.objects.create(
        study=study,
        run=run,
        parameters=parameters | ({"note": note} if note else {}),
        status=StudyPlan.Status.QUEUED,
        progress_total=len(parameters["grid"]) * parameters["replicates"],
        created_by=user,
    )


def plan_create(
    *,
    study: Study,
    user: AbstractBaseUser | None = None,
    **request: Unpack[PlanRequest],
) -> StudyPlan:
    """Simulate the power curve of a study from a pilot run (or the simulator) now and store it.

    With a run, studies of the run's shape are drawn from its cells' answer shares; without,
    from the simulator's defaults (the paper's shape). The same computation as plan_enqueue's
    background task, done in this process. ``note`` is shown with the plan.
    """
    with transaction.atomic():
        queued = _plan_queue(study=study, user=user, **request)
    return plan_execute(plan_id=queued.pk)


@transaction.atomic
def plan_enqueue(
    *,
    study: Study,
    user: AbstractBaseUser | None = None,
    **request: Unpack[PlanRequest],
) -> StudyPlan:
    """Queue a plan for a background worker (plan_task); bad parameters raise ModelingError now.

    The task is queued in the transaction that stores the queued plan.
    """
    queued = _plan_queue(study=study, user=user, **request)
    _task_enqueue(plan_task, queued)
    queued.refresh_from_db()
    return queued


@task()
def plan_task(plan_id: int) -> str:
    """Compute queued plan plan_id in a worker; return the status it ends in."""
    return plan_execute(plan_id=plan_id).status


def plan_execute(*, plan_id: int) -> StudyPlan:
    """Compute queued plan plan_id, reporting simulated studies done, and store the outcome."""
    if not computation_claim(StudyPlan, plan_id):
        return StudyPlan.objects.get(pk=plan_id)
    plan = StudyPlan.objects.select_related("run").get(pk=plan_id)
    parameters = plan.parameters
    started = time.perf_counter()
    try:
        if parameters["source"] == "run" and plan.run is None:
            raise ModelingError([f"Its pilot run #{parameters['run']} was deleted."])
        with computation_heartbeat(StudyPlan, plan_id):
            with_cues = pair_uses_cues(parameters["pair"])
            if plan.run is None and with_cues:
                design = design_from_simulator(
                    seed=parameters["seed"], cues=True, cue_strength=parameters["cue_strength"]
                )
            elif plan.run is None:
                design = design_from_simulator(seed=parameters["seed"])
            else:
                design = design_from_evaluation(plan.run.evaluation)
                if with_cues:
                    design = design_with_cues(design, plan.run.evaluation)
            result = plan_power(
                design,
                grid=parameters["grid"],
                replicates=parameters["replicates"],
                pair=parameters["pair"],
                significance=parameters["significance"],
                power=parameters["power"],
                seed=parameters["seed"],
                progress=progress_writer(StudyPlan, plan_id),
            )
        fields = {"status": StudyPlan.Status.FINISHED, "result": result.to_dict()}
    except ModelingError as error:
        fields = {"status": StudyPlan.Status.FAILED, "error": "\n".join(error.problems)}
    except Exception as error:
        fields = {
            "status": StudyPlan.Status.FAILED,
            "error": _unexpected(error, f"Plan #{plan_id}"),
        }
    fields["duration_ms"] = round(1000 * (time.perf_counter() - started))
    StudyPlan.objects.filter(pk=plan_id).update(**fields)
    plan.refresh_from_db()
    return plan
