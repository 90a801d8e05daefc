"""The base of the project's API views: bodies decoded after authentication, within limits."""

from rest_framework.views import APIView


class BoundedBodyAPIView(APIView):
    """An API view that takes JSON only and decodes every body it is sent within the limits.

    The body is decoded after authentication and the permission checks, so that a caller
    without the right credentials is refused whatever the body holds, and before the handler,
    so that a body the handler would ignore is refused like any other.
    """

    def initial(self, request, *args, **kwargs):
        super().initial(request, *args, **kwargs)
        request.data  # noqa: B018 -- decoding is the point: it raises 400, 413 or 415
