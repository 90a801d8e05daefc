"""URL routes of the staff home page, authentication and the API-token page."""

from django.contrib.auth import views as auth_views
from django.urls import path

from core import token_views
from studies import views
from studies.builder import (
    editor_api,
    editor_views,
    hub_views,
    import_views,
    lexicon_views,
    monologue_views,
    people_views,
    probe_views,
    study_views,
    timing_views,
)

urlpatterns = [
    path("", views.home, name="home"),
    path(
        "accounts/login/",
        auth_views.LoginView.as_view(redirect_authenticated_user=True),
        name="login",
    ),
    path("accounts/logout/", auth_views.LogoutView.as_view(), name="logout"),
    path("tokens/", token_views.token_list, name="tokens"),
    path("tokens/robots/", token_views.robot_new, name="robot-new"),
    path("tokens/<int:user_id>/new/", token_views.token_new, name="token-new"),
    path("tokens/<int:user_id>/revoke/", token_views.token_revoke, name="token-revoke"),
    # The builder: a study as a whole (its texts, a copy, its bundle).
    path("studies/new/", study_views.study_new, name="study-new"),
    path("studies/import/", study_views.study_bundle_import, name="study-bundle-import"),
    path("studies/imports/<int:pk>/", import_views.import_job_page, name="import-job"),
    path(
        "studies/imports/<int:pk>/status.json",
        import_views.import_job_status_json,
        name="import-job-status",
    ),
    path(
        "studies/markdown-preview/",
        study_views.study_markdown_preview,
        name="study-markdown-preview",
    ),
    path("studies/<slug:slug>/edit/", study_views.study_edit, name="study-edit"),
    path(
        "studies/<slug:slug>/duplicate/",
        study_views.study_duplicate_page,
        name="study-duplicate",
    ),
    path(
        "studies/<slug:slug>/bundle.zip",
        study_views.study_bundle_export,
        name="study-bundle-export",
    ),
    path("studies/<slug:slug>/scene/", editor_views.study_scene, name="study-scene"),
    path("studies/<slug:slug>/objects/", editor_views.study_objects, name="study-objects"),
    path(
        "studies/<slug:slug>/objects/add/", editor_views.study_object_add, name="study-object-add"
    ),
    path(
        "studies/<slug:slug>/objects/<int:pk>/polygon/",
        editor_api.ObjectPolygonApi.as_view(),
        name="study-object-polygon",
    ),
    path("studies/<slug:slug>/monologues/", monologue_views.monologues, name="study-monologues"),
    path(
        "studies/<slug:slug>/probe-points/",
        probe_views.probe_points,
        name="study-probe-points",
    ),
    path(
        "studies/<slug:slug>/monologues/<int:pk>/timing/<str:kind>/",
        monologue_views.monologue_timing,
        name="study-monologue-timing",
    ),
    path(
        "studies/<slug:slug>/monologues/<int:pk>/alignment/",
        monologue_views.monologue_alignment,
        name="study-monologue-alignment",
    ),
    path("studies/<slug:slug>/lexicon/", lexicon_views.lexicon, name="study-lexicon"),
    path(
        "studies/<slug:slug>/monologues/<slug:monologue>/",
        timing_views.monologue_page,
        name="study-monologue",
    ),
    path(
        "studies/<slug:slug>/monologues/<slug:monologue>/waveform/",
        timing_views.monologue_waveform,
        name="study-monologue-waveform",
    ),
    path(
        "studies/<slug:slug>/monologues/<slug:monologue>/boundary/",
        timing_views.monologue_boundary,
        name="study-monologue-boundary",
    ),
    path(
        "studies/<slug:slug>/distractors/",
        monologue_views.distractors,
        name="study-distractors",
    ),
    # The study's page comes after /studies/new/ and /studies/import/, which look like slugs.
    path("studies/<slug:slug>/", hub_views.study_page, name="study-page"),
    path("studies/<slug:slug>/people/", people_views.study_people, name="study-people"),
    path("studies/<slug:slug>/launch/", hub_views.launch, name="study-launch"),
    path("studies/<slug:slug>/close/", hub_views.close, name="study-close"),
    path("studies/<slug:slug>/reopen/", hub_views.reopen, name="study-reopen"),
]
