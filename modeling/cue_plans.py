"""Planning csf_mm_ml against csf_ml: designs whose crowd sees cues, from a pilot or the simulator."""

from dataclasses import replace

import numpy as np

from modeling.engine.multimodal import MULTIMODAL_MODELS
from modeling.engine.plan import PlanDesign
from modeling.engine.results import EvaluationResult

# The pair of the planner's cue question: the best estimator with cues against its twin.
CUE_PAIR = ("csf_mm_ml", "csf_ml")
DEFAULT_CUE_STRENGTH = 0.5


def pair_uses_cues(pair: list[str] | tuple[str, ...]) -> bool:
    """Return whether one of the pair's models is a model with cues."""
    return any(model in MULTIMODAL_MODELS for model in pair)


def evaluation_has_cues(evaluation: EvaluationResult) -> bool:
    """Return whether the evaluation's predictions carry their cues (a run with cues)."""
    return evaluation.table_mm is not None and all(
        row.cues is not None for row in evaluation.predictions
    )


def design_with_cues(design: PlanDesign, evaluation: EvaluationResult) -> PlanDesign:
    """Return a pilot's design with the cues of its predictions, indexed as its p_l is.

    The pilot's crowd already reacted to those cues, so the simulated crowds drawn from its
    answer shares do too.
    """
    if not evaluation_has_cues(evaluation):
        raise ValueError("the pilot run was evaluated without cues")
    m_index = {m: k for k, m in enumerate(design.monologues)}
    o_index = {o: k for k, o in enumerate(design.objects)}
    p_c = np.zeros(design.p_l.shape)
    for row in evaluation.predictions:
        p_c[m_index[row.monologue], row.utterance - 1, o_index[row.object]] = row.cues
    return replace(design, p_c=p_c)
