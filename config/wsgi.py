"""WSGI entry point (gunicorn config.wsgi)."""

import gc
import os
from importlib import import_module

from django.conf import settings
from django.core.wsgi import get_wsgi_application
from django.template.loader import get_template
from django.urls import get_resolver

os.environ.setdefault("DJANGO_SETTINGS_MODULE", "config.settings")
application = get_wsgi_application()
# Import every view, and the libraries they use, while the worker starts instead of in its
# first request; then keep the garbage collector from scanning those ~200,000 long-lived
# objects again and again (a full collection of them costs about 60 ms here, landing on
# whichever request triggers it).
import_module(settings.ROOT_URLCONF)
# Likewise the routes' reverse index, which the first {% url %} of a worker built (60 of the
# 85 ms of its first page, the home page after log-in), and the app's own templates.
get_resolver().reverse_dict  # noqa: B018
for _template in sorted((settings.BASE_DIR / "templates").rglob("*.html")):
    get_template(_template.relative_to(settings.BASE_DIR / "templates").as_posix())
gc.freeze()
