"""Settings of the test suite: the project's own, with the development defaults `make` exports."""

import os

# A fresh clone has no environment: without DEBUG the settings refuse to load (no SECRET_KEY).
# An explicit DEBUG=0 in the environment still wins, for a run against production settings.
os.environ.setdefault("DEBUG", "1")

from config.settings import *  # noqa: F403
