"""URL routes of the modeling app: researchers' pages under modeling/, the robot API under api/engine/."""

from django.urls import path, register_converter

from modeling import api, import_views, rating_views, views


class FigureFormat:
    regex = "svg|png|pdf"

    def to_python(self, value: str) -> str:
        return value

    def to_url(self, value: str) -> str:
        return value


register_converter(FigureFormat, "figfmt")

app_name = "modeling"

urlpatterns = [
    # First: a robot calls it many times a second, and routes are tried in order.
    path("api/engine/observe", api.ObserveApi.as_view(), name="observe"),
    # Before the study's page: "import" is a reserved study slug, so it shadows no study.
    path("modeling/import/", import_views.data_study_new, name="data_study_new"),
    path("modeling/<slug:slug>/", views.study_modeling, name="study"),
    path("modeling/<slug:slug>/import/", import_views.data_import, name="data_import"),
    path("modeling/<slug:slug>/runs/", views.run_create, name="run_create"),
    path("modeling/<slug:slug>/export/forms.csv", views.export_forms, name="export_forms"),
    path("modeling/<slug:slug>/compare/", views.compare, name="compare"),
    path("modeling/<slug:slug>/runs/<int:pk>/", views.report, name="report"),
    path("modeling/<slug:slug>/runs/<int:pk>/status.json", views.run_status, name="run_status"),
    path("modeling/<slug:slug>/runs/<int:pk>/report.html", views.report_download, name="download"),
    path(
        "modeling/<slug:slug>/runs/<int:pk>/figures/<slug:name>.<figfmt:fmt>",
        views.figure,
        name="figure",
    ),
    path(
        "modeling/<slug:slug>/runs/<int:pk>/tables/<slug:name>.csv", views.table_csv, name="table"
    ),
    path(
        "modeling/<slug:slug>/runs/<int:pk>/evaluation.json",
        views.evaluation_json,
        name="evaluation",
    ),
    path("modeling/<slug:slug>/runs/<int:pk>/model.json", views.model_json, name="model"),
    path("modeling/<slug:slug>/plan/", views.plan, name="plan"),
    path("modeling/<slug:slug>/rating-forms/", rating_views.rating_forms, name="rating_forms"),
    path("modeling/<slug:slug>/plan/ratings/", rating_views.rating_plan, name="rating_plan"),
    path("modeling/<slug:slug>/plans/<int:pk>/", views.plan_detail, name="plan_detail"),
    path("modeling/<slug:slug>/plans/<int:pk>/status.json", views.plan_status, name="plan_status"),
    path(
        "modeling/<slug:slug>/plans/<int:pk>/power.<figfmt:fmt>",
        views.plan_figure,
        name="plan_figure",
    ),
]
