"""Settings of the test suite: the project's own, with the development defaults `make` exports."""

import os

# A fresh clone has no environment: without DEBUG the settings refuse to load (no SECRET_KEY).
# An explicit DEBUG=0 in the environment still wins, for a run against production settings.
os.environ.setdefault("DEBUG", "1")

from config.settings import *  # noqa: F403

# A Fernet key of the suite's own for the Prolific tokens it stores (pytest-django turns DEBUG
# off, and with it the development key).
PROLIFIC_TOKEN_KEY = PROLIFIC_TOKEN_KEY or "e5e7aOm8FtuYiYgANVMpvUJha0UQ1H19DygpWQ7gsyQ="  # noqa: F405
