"""URL routes of Givenness: each app mounts its own urls module."""

from csp.decorators import csp_update
from django.conf import settings
from django.contrib import admin
from django.urls import include, path, re_path
from drf_spectacular.views import SpectacularAPIView, SpectacularSwaggerSplitView

from studies.views import media

urlpatterns = [
    # Routes are tried in order: modeling first, for the robots' observe call (its first route),
    # the one request that arrives many times a second.
    path("", include("modeling.urls")),
    path("", include("studies.urls")),
    path("", include("annotator.urls")),
    path("", include("survey.urls")),
    path("admin/", admin.site.urls),
    path("api/schema/", SpectacularAPIView.as_view(), name="schema"),
    # Swagger UI with its start-up script and styles in files of their own, as the CSP requires;
    # its style sheet draws its icons as data: images.
    path(
        "api/docs/",
        csp_update({"img-src": ["data:"]})(
            SpectacularSwaggerSplitView.as_view(url_name="schema", template_name="api_docs.html")
        ),
        name="api-docs",
    ),
    # Study media (scene images, utterance audio) are served by the app itself: a study is a
    # handful of small files, and a self-hosted deployment then needs no second server.
    re_path(rf"^{settings.MEDIA_URL.strip('/')}/(?P<path>.*)$", media, name="media"),
]
