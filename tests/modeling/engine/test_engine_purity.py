"""modeling.engine imports and works where Django cannot be imported at all."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]

SCRIPT = """
import sys

class Blocker:
    def find_spec(self, name, path=None, target=None):
        if name == "django" or name.startswith(("django.", "rest_framework")):
            raise ImportError(f"blocked: {name}")
        return None

sys.meta_path.insert(0, Blocker())
try:
    import django
except ImportError:
    pass
else:
    raise SystemExit("the blocker did not block django")

import modeling.engine as engine
study = engine.simulate_study(n_participants=40, n_monologues=2, n_utterances=2, n_objects=2)
result = engine.evaluate(study.linguistic, study.responses, bootstrap=10)
assert result.to_dict()["schema"] == "givenness.evaluation/1"
loaded = sorted(m for m in sys.modules if m == "django" or m.startswith("django."))
assert not loaded, loaded
print("ok")
"""


def test_engine_imports_without_django():
    result = subprocess.run(
        [sys.executable, "-c", SCRIPT], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok"
