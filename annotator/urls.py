"""URL routes of the annotator app: pages under /annotate/, the API under /api/annotator/."""

from django.urls import path

from annotator import api, cue_agreement_views, cue_api, cue_import_views, cue_views, views

app_name = "annotator"

urlpatterns = [
    path("annotate/<slug:slug>/", views.progress, name="progress"),
    path("annotate/<slug:slug>/m/<slug:monologue>/", views.annotate, name="annotate"),
    path("annotate/<slug:slug>/agreement/", views.agreement, name="agreement"),
    path("annotate/<slug:slug>/agreement/adjudicate/", views.adjudicate, name="adjudicate"),
    path("annotate/<slug:slug>/agreement/majority/", views.accept_majority, name="accept-majority"),
    path(
        "annotate/<slug:slug>/agreement/cues/adjudicate/",
        cue_agreement_views.cue_adjudicate,
        name="cue-adjudicate",
    ),
    path("annotate/<slug:slug>/cues/import/", cue_import_views.cue_imports, name="cue-imports"),
    path(
        "annotate/<slug:slug>/cues/import/<int:pk>/",
        cue_import_views.cue_import_map,
        name="cue-import-map",
    ),
    path(
        "annotate/<slug:slug>/cues/sources/<int:pk>/remove/",
        cue_import_views.cue_import_remove,
        name="cue-import-remove",
    ),
    path("annotate/<slug:slug>/manage/", views.manage, name="manage"),
    path("annotate/<slug:slug>/manage/assignments/", views.assignments_save, name="assignments"),
    path("annotate/<slug:slug>/manage/reopen/", views.reopen, name="reopen"),
    path("annotate/<slug:slug>/manage/layers/", cue_views.layers_save, name="layers"),
    path("annotate/<slug:slug>/manage/cue-kinds/", cue_views.kind_add, name="cue-kind-add"),
    path(
        "annotate/<slug:slug>/manage/cue-kinds/remove/",
        cue_views.kind_remove,
        name="cue-kind-remove",
    ),
    path(
        "annotate/<slug:slug>/export/annotations.csv",
        views.export_annotations,
        name="export-annotations",
    ),
    path(
        "annotate/<slug:slug>/export/linguistic.csv",
        views.export_linguistic,
        name="export-linguistic",
    ),
    path("annotate/<slug:slug>/export/cues.csv", views.export_cues, name="export-cues"),
    path(
        "annotate/<slug:slug>/export/cue_intervals.csv",
        views.export_cue_intervals,
        name="export-cue-intervals",
    ),
    path(
        "annotate/<slug:slug>/export/agreement.json",
        views.export_agreement,
        name="export-agreement",
    ),
    path("api/annotator/mentions/", api.MentionCreateApi.as_view(), name="api-mention-create"),
    path("api/annotator/mentions/<int:pk>/", api.MentionDetailApi.as_view(), name="api-mention"),
    path(
        "api/annotator/monologues/<int:pk>/mentions/",
        api.MonologueMentionsApi.as_view(),
        name="api-monologue-mentions",
    ),
    path(
        "api/annotator/monologues/<int:pk>/cues/",
        cue_api.MonologueCuesApi.as_view(),
        name="api-monologue-cues",
    ),
    path("api/annotator/cues/<int:pk>/", cue_api.CueDetailApi.as_view(), name="api-cue"),
    path(
        "api/annotator/monologues/<int:pk>/undo/", api.MonologueUndoApi.as_view(), name="api-undo"
    ),
    path(
        "api/annotator/monologues/<int:pk>/redo/", api.MonologueRedoApi.as_view(), name="api-redo"
    ),
    path(
        "api/annotator/monologues/<int:pk>/checks/",
        api.MonologueChecksApi.as_view(),
        name="api-checks",
    ),
    path(
        "api/annotator/monologues/<int:pk>/submit/",
        api.MonologueSubmitApi.as_view(),
        name="api-submit",
    ),
    path(
        "api/annotator/monologues/<int:pk>/suggestions/",
        api.MonologueSuggestionsApi.as_view(),
        name="api-suggestions",
    ),
    path(
        "api/annotator/suggestions/rejections/",
        api.SuggestionRejectApi.as_view(),
        name="api-suggestion-reject",
    ),
    path(
        "api/annotator/studies/<slug:slug>/adjudications/",
        api.AdjudicationApi.as_view(),
        name="api-adjudicate",
    ),
    path(
        "api/annotator/studies/<slug:slug>/agreement/",
        api.AgreementApi.as_view(),
        name="api-agreement",
    ),
]
