"""The API's one answer to a service's refusal: a 400 whose detail the page or robot can show."""

from django.core.exceptions import ValidationError
from rest_framework import status
from rest_framework.response import Response
from rest_framework.views import exception_handler as drf_exception_handler
from rest_framework.views import set_rollback

from modeling.engine.problems import Problems


def exception_handler(exc: Exception, context: dict) -> Response | None:
    """Answer a service's ValidationError or Problems with a 400; leave the rest to DRF."""
    if isinstance(exc, ValidationError):
        body = {"detail": " ".join(exc.messages)}
    elif isinstance(exc, Problems):
        body = {"detail": "; ".join(exc.problems), "problems": exc.problems}
    else:
        return drf_exception_handler(exc, context)
    # As DRF does for the errors it answers: a request's atomic block keeps none of its writes.
    set_rollback()
    return Response(body, status=status.HTTP_400_BAD_REQUEST)
