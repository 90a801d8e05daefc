"""JSON bodies are refused when too large, too deep or not JSON, with the reason."""

import pytest

from core.api_views import BoundedBodyAPIView
from core.bodies import MAX_BODY_BYTES, MAX_DEPTH, BodyError, decode_json


def test_a_small_body_decodes():
    assert decode_json(b'{"a": [1, {"b": "c"}]}') == {"a": [1, {"b": "c"}]}


@pytest.mark.parametrize("depth", [MAX_DEPTH + 1, 1000, 100_000])
def test_a_body_nested_too_deep_is_refused(depth):
    with pytest.raises(BodyError, match="nested more than") as caught:
        decode_json(b"[" * depth + b"]" * depth, max_bytes=10**6)
    assert caught.value.status == 400


def test_a_body_at_the_depth_limit_decodes():
    assert decode_json(b"[" * MAX_DEPTH + b"]" * MAX_DEPTH) is not None


def test_a_large_body_is_refused_with_413():
    with pytest.raises(BodyError, match="larger than") as caught:
        decode_json(b'"' + b"x" * MAX_BODY_BYTES + b'"')
    assert caught.value.status == 413


@pytest.mark.parametrize(
    "raw", [b"{", b"NaN", b'{"t": Infinity}', b"\xff\xfe", b"1" * 5000], ids=str
)
def test_what_is_not_json_is_refused(raw):
    with pytest.raises(BodyError, match="not valid JSON"):
        decode_json(raw)


def drf_views(patterns=None, prefix=""):
    """Yield (route, view class) of every DRF view the URL configuration serves."""
    from django.urls import URLResolver, get_resolver
    from rest_framework.views import APIView

    for pattern in get_resolver().url_patterns if patterns is None else patterns:
        if isinstance(pattern, URLResolver):
            yield from drf_views(pattern.url_patterns, prefix + str(pattern.pattern))
            continue
        view = getattr(pattern.callback, "cls", None)
        if view is not None and issubclass(view, APIView):
            yield prefix + str(pattern.pattern), view


def test_every_api_view_decodes_its_body_within_the_limits():
    """A new endpoint that forgets the base class fails here (the schema views read no body)."""
    unbounded = [
        route
        for route, view in drf_views()
        if not issubclass(view, BoundedBodyAPIView)
        and not view.__module__.startswith("drf_spectacular.")
    ]
    assert unbounded == []
    assert len([route for route, _ in drf_views()]) >= 11
