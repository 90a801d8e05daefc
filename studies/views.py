"""Pages shared by every app: the staff home page and the study media files."""

from pathlib import PurePosixPath

from django.conf import settings
from django.contrib.auth.decorators import login_required
from django.http import HttpRequest, HttpResponse
from django.shortcuts import render
from django.utils.http import content_disposition_header
from django.views.static import serve

from studies.audio import AUDIO_TYPES
from studies.images import IMAGE_TYPES
from studies.selectors import study_list

MEDIA_TYPES = {**IMAGE_TYPES, **AUDIO_TYPES}
# A medium opened by its URL is a document of its own: it may show itself and its inline
# pictures, but run no script, load nothing else and share no origin with the app.
MEDIA_POLICY = (
    "sandbox; default-src 'none'; img-src 'self' data:; media-src 'self'; "
    "style-src 'unsafe-inline'; frame-ancestors 'none'"
)


@login_required
def home(request: HttpRequest) -> HttpResponse:
    """List the studies with links to each app's pages for them."""
    return render(request, "studies/home.html", {"studies": study_list()})


def media(request: HttpRequest, path: str) -> HttpResponse:
    """Serve an uploaded study file (scene image, audio) from MEDIA_ROOT, inert."""
    # serve() refuses paths that normalise to outside MEDIA_ROOT (.., absolute paths).
    response = serve(request, path, document_root=settings.MEDIA_ROOT)
    name = PurePosixPath(path)
    content_type = MEDIA_TYPES.get(name.suffix.lower())
    if content_type is None:
        response["Content-Type"] = "application/octet-stream"
        response["Content-Disposition"] = content_disposition_header(True, name.name)
    else:
        response["Content-Type"] = content_type
    response["X-Content-Type-Options"] = "nosniff"
    response["Content-Security-Policy"] = MEDIA_POLICY
    response["Cache-Control"] = "public, max-age=3600"
    return response
