"""The API's one error path: a service's refusal is a 400 with its message, every problem listed."""

from django.core.exceptions import PermissionDenied, ValidationError
from rest_framework.permissions import AllowAny
from rest_framework.test import APIRequestFactory
from rest_framework.views import APIView

from modeling.engine.problems import Problems


def answer_to(error: Exception):
    """Return the API's answer to a view whose service raised error."""

    class Refusing(APIView):
        authentication_classes = []
        permission_classes = [AllowAny]
        throttle_classes = []

        def post(self, request):
            raise error

    return Refusing.as_view()(APIRequestFactory().post("/", {}, format="json"))


def test_a_service_validation_error_is_a_400_with_its_message():
    response = answer_to(ValidationError("The span 4..2 is outside the text (0..3)."))
    assert response.status_code == 400
    assert response.data == {"detail": "The span 4..2 is outside the text (0..3)."}


def test_a_validation_error_of_several_fields_gives_every_message():
    response = answer_to(ValidationError({"polygon": ["Too few points."], "label": ["Empty."]}))
    assert response.status_code == 400
    assert response.data == {"detail": "Too few points. Empty."}


def test_problems_are_a_400_listing_every_problem():
    problems = ["utterance['lamp']: unknown object", "beliefs['box']: does not sum to 1"]
    response = answer_to(Problems(problems))
    assert response.status_code == 400
    assert response.data == {"detail": "; ".join(problems), "problems": problems}


def test_a_permission_denied_is_left_to_drf_as_a_403():
    assert answer_to(PermissionDenied("Only researchers can do this.")).status_code == 403
