"""What the log-in lock-out (django-axes) takes from the project: the client's address, its page."""

import ipaddress
from math import ceil

from axes.helpers import get_cool_off, get_failure_limit
from django.http import HttpRequest, HttpResponse
from django.shortcuts import render
from django.utils import timezone
from rest_framework.throttling import BaseThrottle


def client_address(request: HttpRequest) -> str | None:
    """Return the client's address as the API throttles see it (REST_FRAMEWORK's NUM_PROXIES)."""
    address = BaseThrottle().get_ident(request)
    try:
        return str(ipaddress.ip_address(address))
    except ValueError:
        # axes keeps the address in an IP field: a forwarded value that is no address (a proxy
        # set up wrongly) counts as the peer's address instead of failing the log-in.
        return request.META.get("REMOTE_ADDR")


def lockout_response(
    request: HttpRequest, original_response: HttpResponse | None, credentials: dict | None
) -> HttpResponse:
    """Answer a refused log-in: why it was refused and when to try again, as a page."""
    cool_off = get_cool_off(request)
    seconds = ceil(cool_off.total_seconds())
    response = render(
        request,
        "registration/locked_out.html",
        {
            "failure_limit": get_failure_limit(request, credentials),
            "minutes": ceil(seconds / 60),
            "until": timezone.localtime() + cool_off,
        },
        status=429,
    )
    response["Retry-After"] = str(seconds)
    return response
