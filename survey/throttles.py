"""How often one address may enter a study: enough to stop a script, never a lab's shared address."""

from functools import wraps
from math import ceil

from django.http import HttpRequest, HttpResponse
from django.shortcuts import render
from rest_framework.throttling import SimpleRateThrottle


class EntryThrottle(SimpleRateThrottle):
    """DRF's rate throttle per client address, at the rate named participant_entry."""

    scope = "participant_entry"

    def get_cache_key(self, request, view):
        return self.cache_format % {"scope": self.scope, "ident": self.get_ident(request)}


def entry_throttled(view):
    """Answer 429 with a page saying when to come back once an address entered too often."""

    @wraps(view)
    def wrapper(request: HttpRequest, *args, **kwargs) -> HttpResponse:
        throttle = EntryThrottle()
        if throttle.allow_request(request, view):
            return view(request, *args, **kwargs)
        seconds = ceil(throttle.wait() or 1)
        response = render(
            request, "survey/throttled.html", {"minutes": ceil(seconds / 60)}, status=429
        )
        response["Retry-After"] = str(seconds)
        return response

    return wrapper
