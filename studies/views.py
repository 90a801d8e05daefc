"""Pages shared by every app: the staff home page and the study media files."""

from django.conf import settings
from django.contrib.auth.decorators import login_required
from django.http import HttpRequest, HttpResponse
from django.shortcuts import render
from django.views.static import serve

from studies.selectors import study_list


@login_required
def home(request: HttpRequest) -> HttpResponse:
    """List the studies with links to each app's pages for them."""
    return render(request, "studies/home.html", {"studies": study_list()})


def media(request: HttpRequest, path: str) -> HttpResponse:
    """Serve an uploaded study file (scene image, audio) from MEDIA_ROOT."""
    response = serve(request, path, document_root=settings.MEDIA_ROOT)
    response["Cache-Control"] = "public, max-age=3600"
    return response
