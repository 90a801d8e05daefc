"""Decode JSON request bodies within limits of size and depth, before any field is trusted."""

import json

from rest_framework import exceptions, parsers, status

# Every body the app accepts is small (a mention, an observe call with a few hundred objects, a
# batch of participant events); anything larger is a mistake or an attack.
MAX_BODY_BYTES = 256 * 1024
# The deepest body the app accepts nests three levels; the margin is for clients' own wrappers.
MAX_DEPTH = 16


class BodyError(ValueError):
    """A request body that is too large, too deep or not JSON; `status` is the HTTP answer."""

    def __init__(self, message: str, status: int = 400):
        super().__init__(message)
        self.status = status


def decode_json(raw: bytes, *, max_bytes: int = MAX_BODY_BYTES, max_depth: int = MAX_DEPTH):
    """Return the JSON value of raw, or raise BodyError saying what is wrong with it."""
    if len(raw) > max_bytes:
        raise BodyError(f"The body is larger than {max_bytes} bytes.", status=413)
    try:
        value = json.loads(raw, parse_constant=_refuse_constant)
    except RecursionError:
        raise BodyError(f"The JSON is nested more than {max_depth} levels deep.") from None
    except ValueError as error:  # JSONDecodeError, UnicodeDecodeError, too many digits
        raise BodyError(f"The body is not valid JSON: {error}") from None
    if _deeper_than(value, max_depth):
        raise BodyError(f"The JSON is nested more than {max_depth} levels deep.")
    return value


def _refuse_constant(name: str):
    raise ValueError(f"{name} is not a JSON number")


def _deeper_than(value, limit: int) -> bool:
    # Iterative, so that measuring a deep value cannot itself exhaust the stack.
    stack = [(value, 1)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, dict):
            children = item.values()
        elif isinstance(item, list):
            children = item
        else:
            continue
        if depth > limit:
            return True
        stack.extend((child, depth + 1) for child in children)
    return False


class PayloadTooLarge(exceptions.APIException):
    status_code = status.HTTP_413_REQUEST_ENTITY_TOO_LARGE
    default_detail = "The request body is too large."
    default_code = "payload_too_large"


class BoundedJSONParser(parsers.JSONParser):
    """DRF's JSON parser, refusing bodies over MAX_BODY_BYTES or nested over MAX_DEPTH."""

    def parse(self, stream, media_type=None, parser_context=None):
        raw = stream.read(MAX_BODY_BYTES + 1) if stream is not None else b""
        try:
            return decode_json(raw)
        except BodyError as error:
            if error.status == 413:
                raise PayloadTooLarge(str(error)) from None
            raise exceptions.ParseError(str(error)) from None
