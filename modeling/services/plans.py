"""Study plans: the power curve of a study simulated from a pilot run or the simulator."""

import time
from typing import Any, TypedDict, Unpack

from django.contrib.auth.models import AbstractBaseUser
from django.db import transaction
from django_tasks import task

from modeling.cue_plans import (
    DEFAULT_CUE_STRENGTH,
    design_with_cues,
    evaluation_has_cues,
    pair_uses_cues,
)
from modeling.engine.plan import (
    check_plan_parameters,
    design_from_evaluation,
    designs_from_simulator,
    plan_power,
)
from modeling.models import ModelRun, StudyPlan
from modeling.services.computations import _task_enqueue, _unexpected, computations_stalled_fail
from modeling.services.errors import ModelingError
from modeling.services.runs import MAX_SEED, _is_whole
from studies.computations import (
    computation_claim,
    computation_heartbeat,
    progress_writer,
)
from studies.models import Study

PLAN_SOURCES = ("simulator", "run")
PLAN_DEFAULT_GRID = (2, 4, 8, 16, 32)
PLAN_DEFAULT_REPLICATES = 100
PLAN_MAX_REPLICATES = 400
PLAN_MAX_GRID_POINTS = 10
PLAN_MAX_PER_CELL = 200
PLAN_MAX_DESIGNS = 20
# Grid points x replicates x designs bounds a plan's time in the worker: about 5 ms a simulated
# study, some 3 s with csf_ml (which refits every fold, from several starts on a small study's
# data), so at most about 20 minutes, or 100 with csf_ml.
PLAN_MAX_SIMULATIONS = 2_000


def plan_parameters_check(
    *,
    run: ModelRun | None,
    grid: Any,
    replicates: Any,
    pair: Any,
    power: Any,
    seed: Any,
    design_seed: Any = None,
    designs: Any = 1,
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
    if (
        isinstance(designs, bool)
        or not _is_whole(designs)
        or not 1 <= int(designs) <= PLAN_MAX_DESIGNS
    ):
        problems.append(
            f"designs must be a whole number from 1 to {PLAN_MAX_DESIGNS}, not {designs!r}."
        )
        designs = 1
    designs = int(designs)
    if design_seed is not None and (
        isinstance(design_seed, bool)
        or not _is_whole(design_seed)
        or not 0 <= int(design_seed) <= MAX_SEED
    ):
        problems.append(
            f"design seed must be a whole number from 0 to {MAX_SEED}, not {design_seed!r}."
        )
    if run is not None and designs != 1:
        problems.append("Several designs need the simulator: a pilot run's design is its own.")
    if run is not None and design_seed is not None:
        problems.append("A design seed is for the simulator: a pilot run's design is its own.")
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
        elif grid and len(grid) * replicates * designs > PLAN_MAX_SIMULATIONS:
            times = " times designs" if designs > 1 else ""
            problems.append(
                f"grid sizes times replicates{times} must be at most {PLAN_MAX_SIMULATIONS} "
                f"here, not {len(grid) * replicates * designs}; the command line plans without "
                "this bound."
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
        "design_seed": None if run is not None else int(design_seed or 0),
        "designs": designs,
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
    design_seed: Any
    designs: Any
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
    design_seed: Any = None,
    designs: Any = 1,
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
        design_seed=design_seed,
        designs=designs,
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
        progress_total=len(parameters["grid"]) * parameters["replicates"] * parameters["designs"],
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
            if plan.run is None:
                # A plan queued before the design seed was its own drew its design from seed.
                cues = (
                    {"cues": True, "cue_strength": parameters["cue_strength"]} if with_cues else {}
                )
                design = designs_from_simulator(
                    designs=parameters.get("designs", 1),
                    design_seed=parameters.get("design_seed", parameters["seed"]),
                    **cues,
                )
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
