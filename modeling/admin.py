"""Admin of model runs: read-only, since a run is never edited."""

from django.contrib import admin

from modeling.models import ModelRun
from studies.access import StudyScopedAdmin


@admin.register(ModelRun)
class ModelRunAdmin(StudyScopedAdmin, admin.ModelAdmin):
    list_display = (
        "id",
        "study",
        "status",
        "alpha",
        "fsm",
        "q1_only",
        "seed",
        "source",
        "n_participants",
        "created_by",
        "created_at",
    )
    list_filter = ("study", "status", "fsm", "source")
    # Both can be megabytes: the downloads and the engine's files hold them.
    exclude = ("evaluation_json", "inputs")
    readonly_fields = [
        f.name
        for f in ModelRun._meta.get_fields()
        if f.concrete and f.name not in ("evaluation_json", "inputs")
    ]

    def has_add_permission(self, request):
        return False

    def has_change_permission(self, request, obj=None):
        return False
