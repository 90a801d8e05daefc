"""URL routes of Givenness: each app mounts its own urls module."""

from functools import wraps

from csp.decorators import csp_update
from django.conf import settings
from django.contrib import admin
from django.urls import include, path, re_path
from drf_spectacular.views import SpectacularAPIView, SpectacularSwaggerSplitView

from core.roles import researcher_required
from studies.views import media


def api_docs_view(view):
    """Let researchers open view, and everyone when settings.API_DOCS_PUBLIC is on."""
    for_researchers = researcher_required(view)

    @wraps(view)
    def checked(request, *args, **kwargs):
        # Read per request, so that the setting decides without a new URL configuration.
        chosen = view if settings.API_DOCS_PUBLIC else for_researchers
        return chosen(request, *args, **kwargs)

    return checked


urlpatterns = [
    # Routes are tried in order: modeling first, for the robots' observe call (its first route),
    # the one request that arrives many times a second.
    path("", include("modeling.urls")),
    path("", include("studies.urls")),
    path("", include("annotator.urls")),
    path("", include("survey.urls")),
    path("admin/", admin.site.urls),
    path("api/schema/", api_docs_view(SpectacularAPIView.as_view()), name="schema"),
    # Swagger UI with its start-up script and styles in files of their own, as the CSP requires;
    # its style sheet draws its icons as data: images.
    path(
        "api/docs/",
        api_docs_view(
            csp_update({"img-src": ["data:"]})(
                SpectacularSwaggerSplitView.as_view(
                    url_name="schema", template_name="api_docs.html"
                )
            )
        ),
        name="api-docs",
    ),
    # Study media (scene images, utterance audio) are served by the app itself: a study is a
    # handful of small files, and a self-hosted deployment then needs no second server.
    re_path(rf"^{settings.MEDIA_URL.strip('/')}/(?P<path>.*)$", media, name="media"),
]
