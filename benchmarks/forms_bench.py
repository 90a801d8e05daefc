"""Benchmark of the form models (docs/design.md protocol 3, steps 25-26) on exported studies.

Usage: .venv/bin/python benchmarks/forms_bench.py DIR [DIR ...] [--repeat 20]
Each DIR holds a study's linguistic.csv, responses.csv and forms.csv, as
``manage.py export_engine_data <study> DIR`` writes them (the demo studies: ofai-tube,
tea-kitchen). Times, in CPU seconds of this process (BLAS held to one thread), the form models
alone (features, the four models in every fold, the choices and the tree on all data) and the
whole evaluation with and without forms (bootstrap 0), best of --repeat.
"""

import argparse
import os
import sys
import time
from pathlib import Path

for variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(variable, "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from modeling.engine.evaluation import evaluate, uniform_fold_beliefs  # noqa: E402
from modeling.engine.form_models import referring_forms  # noqa: E402
from modeling.engine.inputs import parse_forms, parse_inputs  # noqa: E402
from modeling.engine.io import read_forms, read_linguistic, read_responses  # noqa: E402
from modeling.engine.study import study_arrays  # noqa: E402


def best(repeat: int, work) -> float:
    """Return the least CPU time of repeat calls of work."""
    times = []
    for _ in range(repeat):
        start = time.process_time()
        work()
        times.append(time.process_time() - start)
    return min(times)


def measure(folder: Path, repeat: int) -> None:
    """Print the form models' and the evaluation's CPU time on one exported study."""
    linguistic = read_linguistic(folder / "linguistic.csv")
    responses = read_responses(folder / "responses.csv")
    forms = read_forms(folder / "forms.csv")
    table, parsed = parse_inputs(linguistic, responses)
    study = study_arrays(table, parsed)
    forms_table, problems = parse_forms(forms, table)
    assert not problems, problems

    def form_models():
        return referring_forms(
            monologues=study.monologues,
            objects=study.objects,
            lengths=study.lengths,
            p_l=study.p_l,
            beliefs=uniform_fold_beliefs(study, alpha=0.0),
            forms=forms_table,
        )

    result = form_models()
    alone = best(repeat, form_models)
    without = best(max(1, repeat // 4), lambda: evaluate(linguistic, responses, bootstrap=0))
    with_forms = best(
        max(1, repeat // 4), lambda: evaluate(linguistic, responses, bootstrap=0, forms=forms)
    )
    print(
        f"{folder.name}: {len(study.monologues)} monologues, {result.n} expressions, "
        f"{len(result.choices)} choices: form models {1000 * alone:.1f} ms (target < 1 s); "
        f"evaluation {1000 * without:.1f} ms without forms, {1000 * with_forms:.1f} ms with"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path)
    parser.add_argument("--repeat", type=int, default=20)
    args = parser.parse_args()
    for folder in args.folders:
        measure(folder, args.repeat)


if __name__ == "__main__":
    main()
