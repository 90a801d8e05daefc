"""URLconf of the load benchmarks: the project's routes plus bare Django views as floors."""

import secrets

from django.contrib.sessions.models import Session
from django.db import transaction
from django.http import HttpRequest, JsonResponse
from django.urls import include, path
from django.utils import timezone


def bare(request: HttpRequest) -> JsonResponse:
    """Answer with a constant JSON body: the server's floor for one request."""
    return JsonResponse({"ok": True})


def bare_read(request: HttpRequest) -> JsonResponse:
    """Make one ORM query and answer JSON: the floor for a request that reads the database."""
    return JsonResponse({"ok": not Session.objects.filter(session_key="none").exists()})


def bare_write(request: HttpRequest) -> JsonResponse:
    """Insert one row in a transaction and answer JSON: the floor for a request that stores."""
    with transaction.atomic():
        Session.objects.create(
            session_key=secrets.token_hex(16), session_data="", expire_date=timezone.now()
        )
    return JsonResponse({"ok": True})


urlpatterns = [
    path("bench/bare/", bare),
    path("bench/bare-read/", bare_read),
    path("bench/bare-write/", bare_write),
    path("", include("config.urls")),
]
