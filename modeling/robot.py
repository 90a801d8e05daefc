"""The robot's observe call: one step of a finished run's filter, computed and not stored."""

from typing import Any

from modeling.engine.filter import INFORMED_PRIOR, UNIFORM_PRIOR, CognitiveStatusFilter
from modeling.engine.problems import Problems
from modeling.engine.robot import CognitiveStatusEngine, linguistic_distribution
from modeling.models import ModelRun


def engine_observe(
    *,
    run: ModelRun,
    beliefs: dict[str, Any] | None,
    utterance: dict[str, Any],
    prior: str = "uniform",
) -> dict[str, dict]:
    """Return beliefs, most probable status and licensed referring form after one utterance.

    Without beliefs every object the run was trained on starts at the prior; with beliefs only
    those objects (and any the utterance names) are tracked. Raises Problems naming each
    unknown object and each bad status or distribution.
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
        raise Problems(problems)
    return {
        "beliefs": engine.observe(utterance),
        "status": engine.statuses(),
        "referring_form": engine.referring_forms(),
    }
