"""The robot's observe call: one step of a finished run's filter, computed and not stored."""

from typing import Any

import numpy as np

from modeling.engine.filter import INFORMED_PRIOR, UNIFORM_PRIOR, CognitiveStatusFilter
from modeling.engine.form_models import MAX_STEPS_SINCE, form_choices
from modeling.engine.problems import Problems
from modeling.engine.robot import (
    CognitiveStatusEngine,
    check_table_mm,
    cue_distribution,
    linguistic_distribution,
)
from modeling.models import ModelRun


def engine_observe(
    *,
    run: ModelRun,
    beliefs: dict[str, Any] | None,
    utterance: dict[str, Any],
    prior: str = "uniform",
    steps_since_mention: dict[str, Any] | None = None,
    cues: dict[str, Any] | None = None,
) -> dict[str, dict]:
    """Return beliefs, most probable status and licensed referring form after one utterance.

    With cues (an object's gaze or gesture during the utterance; objects left out had none) the
    run's table with cues is used, which only a run of a study with cues has; without, the
    linguistic-only table, as for every run.

    Without beliefs every object the run was trained on starts at the prior; with beliefs only
    those objects (and any the utterance names) are tracked. A run with a form tree also
    returns the form the tree chooses for each object (``form``) and the steps since each was
    last mentioned (``steps_since_mention``), which the robot sends back with the next
    utterance as it does the beliefs. Raises Problems naming each unknown object and each bad
    status, distribution or step count.
    """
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
    if cues is not None and run.table_mm is None:
        problems.append(
            f"cues: run {run.pk} was evaluated without cues (its study had none), so it has no "
            "table with cues; leave cues out"
        )
    for obj, value in (cues or {}).items():
        if obj not in known:
            problems.append(
                f"cues: unknown object {obj!r} (run {run.pk} knows {', '.join(objects)})"
            )
            continue
        try:
            cue_distribution(value)
        except (ValueError, TypeError) as error:
            problems.append(f"cues[{obj!r}]: {error}")
    for obj, value in (steps_since_mention or {}).items():
        if obj not in known:
            problems.append(f"steps_since_mention: unknown object {obj!r}")
        elif type(value) is not int or not 1 <= value <= MAX_STEPS_SINCE:
            problems.append(
                f"steps_since_mention[{obj!r}]: must be a whole number from 1 to "
                f"{MAX_STEPS_SINCE}, not {value!r}"
            )
    estimator = CognitiveStatusFilter.from_table(
        run.table, prior=UNIFORM_PRIOR if prior == "uniform" else INFORMED_PRIOR
    )
    with_cues = cues is not None and run.table_mm is not None
    engine = CognitiveStatusEngine(
        estimator,
        objects if beliefs is None else (),
        table_mm=check_table_mm(run.table_mm) if with_cues else None,
    )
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
        raise Problems(problems)
    result = {
        "beliefs": engine.observe(utterance, cues) if with_cues else engine.observe(utterance),
        "status": engine.statuses(),
        "referring_form": engine.referring_forms(),
    }
    if run.form_tree is not None:
        forms, since = form_choices(
            run.form_tree,
            {obj: np.asarray(b) for obj, b in result["beliefs"].items()},
            {obj: linguistic_distribution(v) for obj, v in utterance.items()},
            steps_since_mention or {},
        )
        result |= {"form": forms, "steps_since_mention": since}
    return result
