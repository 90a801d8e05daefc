"""Entry point of ``python -m modeling.engine``."""

import sys

from .cli import main

sys.exit(main())
