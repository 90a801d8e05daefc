"""Model runs: check a run's parameters, capture its data, queue it and compute it."""

import hashlib
import logging
import math
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypedDict, Unpack

from django.contrib.auth.models import AbstractBaseUser
from django.db import IntegrityError, transaction
from django.utils import timezone
from django_tasks import task

from modeling import selectors
from modeling.cue_data import CUES_NAME, run_cues
from modeling.engine.evaluation import (
    FORMS_PROTOCOL_VERSION,
    PROTOCOL_VERSION,
    TrainingSet,
    evaluate,
)
from modeling.engine.fsm import FSM_VARIANTS
from modeling.engine.inputs import InputError
from modeling.engine.io import (
    read_cues,
    read_forms,
    read_linguistic,
    read_responses,
    write_engine_csvs,
    write_outputs,
)
from modeling.engine.statuses import Q1_ONLY_OPTIONS
from modeling.models import ModelRun
from modeling.provenance import computed_with
from modeling.reports import figure_files
from modeling.services.computations import _task_enqueue, _unexpected, computations_stalled_fail
from modeling.services.data import (
    FORMS_NAME,
    LINGUISTIC_NAME,
    RESPONSES_NAME,
    SOURCES,
    _no_data_problems,
    _training_data,
    data_fingerprint,
    run_forms,
)
from modeling.services.errors import ModelingError
from studies.computations import (
    computation_claim,
    computation_heartbeat,
    progress_writer,
)
from studies.models import Study

logger = logging.getLogger(__name__)

MAX_BOOTSTRAP = 20_000
MAX_SEED = 2**32 - 1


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


@task()
def model_run_task(run_id: int) -> str:
    """Compute queued run run_id in a worker, then draw its report's figures; return its status."""
    run = model_run_execute(run_id=run_id)
    if run.is_finished:
        # Seconds of drawing, done here once rather than in the first request for the report's
        # figures or its download; the run is already shown as finished meanwhile. A figure
        # that cannot be drawn is left to its request, which shows why.
        try:
            figure_files.figures_draw(run)
        except Exception:
            logger.exception("Run #%s: drawing its report's figures failed", run_id)
    return run.status


def _train_fingerprint(trained_on: list[dict]) -> str:
    """Return the sha256 naming the training sets in order, or '' for none."""
    if not trained_on:
        return ""
    joined = "\n".join(f"{entry['study']} {entry['fingerprint']}" for entry in trained_on)
    return hashlib.sha256(joined.encode()).hexdigest()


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
