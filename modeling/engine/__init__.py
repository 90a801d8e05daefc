"""Pure numerical core of Givenness: the Cognitive Status Filter, the FSM and their evaluation."""

from .agreement import Agreement, agreement
from .comparison import Comparison, compare, mcnemar_counts
from .evaluation import MODELS, evaluate
from .filter import CognitiveStatusFilter, table_from_counts
from .fsm import fsm_table
from .inputs import InputError, validate_inputs, validate_linguistic
from .io import read_linguistic, read_responses, write_engine_csvs, write_outputs
from .linguistic import annotator_labels, linguistic_from_mentions
from .metrics import Accuracy, accuracy
from .report import render_markdown
from .results import SCHEMA, EvaluationResult
from .robot import CognitiveStatusEngine, observe
from .simulate import SimulatedStudy, simulate_responses, simulate_study
from .statuses import COGNITIVE_STATUSES, LINGUISTIC_STATUSES, code_answers

__all__ = [
    "COGNITIVE_STATUSES",
    "LINGUISTIC_STATUSES",
    "MODELS",
    "SCHEMA",
    "Accuracy",
    "Agreement",
    "CognitiveStatusEngine",
    "CognitiveStatusFilter",
    "Comparison",
    "EvaluationResult",
    "InputError",
    "SimulatedStudy",
    "accuracy",
    "agreement",
    "annotator_labels",
    "code_answers",
    "compare",
    "evaluate",
    "fsm_table",
    "linguistic_from_mentions",
    "mcnemar_counts",
    "observe",
    "read_linguistic",
    "read_responses",
    "render_markdown",
    "simulate_responses",
    "simulate_study",
    "table_from_counts",
    "validate_inputs",
    "validate_linguistic",
    "write_engine_csvs",
    "write_outputs",
]
