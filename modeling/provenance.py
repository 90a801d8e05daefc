"""What a model run is computed with: the numerical libraries' versions and the project's commit."""

import functools
import importlib.metadata
import subprocess

from django.conf import settings

LIBRARIES = ("numpy", "pandas", "scipy", "statsmodels")


@functools.cache
def project_commit() -> str:
    """Return the commit the code runs from: GIVENNESS_COMMIT, else git's HEAD, else ''."""
    if settings.GIVENNESS_COMMIT:
        return settings.GIVENNESS_COMMIT
    try:
        found = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=settings.BASE_DIR,
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return ""  # a deployment without git and without GIVENNESS_COMMIT
    return found.stdout.strip()


def computed_with() -> dict[str, str]:
    """Return the versions of the numerical libraries and the project's commit, by name."""
    versions = {name: importlib.metadata.version(name) for name in LIBRARIES}
    return versions | {"givenness": project_commit()}
