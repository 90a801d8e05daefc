"""What a run's report shows: its evaluation as shown and the warnings of a small sample."""

from dataclasses import replace

from modeling import selectors
from modeling.engine.results import EvaluationResult
from modeling.engine.sample import small_sample_warnings
from modeling.models import ModelRun


def shown_evaluation(run: ModelRun) -> EvaluationResult:
    """Return the run's evaluation as its report shows it.

    A run trained on other studies only shows their models and the baselines; the engine also
    evaluates the leave-one-out models on the test study (protocol step 20), which stay in
    evaluation.json and in the Holm adjustment, and which a run trained on both shows too.
    """
    evaluation = run.evaluation
    if run.train_on != ModelRun.TrainOn.OTHER:
        return evaluation
    models = tuple(m for m in evaluation.models if not m.endswith("_loo"))
    kept = set(models)

    def shown(pair) -> bool:
        return pair.a in kept and pair.b in kept

    boot = evaluation.bootstrap
    return replace(
        evaluation,
        models=models,
        comparisons=tuple(c for c in evaluation.comparisons if shown(c)),
        bootstrap=replace(
            boot,
            accuracy={m: v for m, v in boot.accuracy.items() if m in kept},
            difference=tuple(d for d in boot.difference if shown(d)),
        ),
    )


def sample_warnings(run: ModelRun, evaluation: EvaluationResult | None = None) -> list[str]:
    """Return why the run's accuracies cannot be read beside the paper's, against its study's target."""
    return small_sample_warnings(
        evaluation or run.evaluation, selectors.target_per_cell(study=run.study)
    )
