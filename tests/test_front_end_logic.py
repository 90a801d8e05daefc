"""The front end's pure modules pass their own tests (`node --test tests/js/`)."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest
from django.conf import settings


def test_the_node_tests_of_the_pure_front_end_modules_pass():
    node = shutil.which("node")
    if node is None:
        if os.environ.get("CI"):
            pytest.fail("CI is set and node was not found: the front end's tests cannot run")
        pytest.skip("node was not found: the front end's pure modules are not tested")
    folder = Path(settings.BASE_DIR) / "tests" / "js"
    tests = sorted(str(path) for path in folder.glob("*.test.mjs"))
    assert tests, "tests/js holds no *.test.mjs"
    result = subprocess.run(
        [node, "--test", *tests], capture_output=True, text=True, timeout=120, check=False
    )
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-2000:]
