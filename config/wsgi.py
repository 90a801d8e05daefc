"""WSGI entry point (gunicorn config.wsgi)."""

import gc
import os
from importlib import import_module

from django.conf import settings
from django.core.wsgi import get_wsgi_application

os.environ.setdefault("DJANGO_SETTINGS_MODULE", "config.settings")
application = get_wsgi_application()
# Import every view, and the libraries they use, while the worker starts instead of in its
# first request; then keep the garbage collector from scanning those ~200,000 long-lived
# objects again and again (a full collection of them costs about 60 ms here, landing on
# whichever request triggers it).
import_module(settings.ROOT_URLCONF)
gc.freeze()
