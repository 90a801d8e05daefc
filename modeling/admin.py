"""Admin of model runs: read-only, since a run is never edited."""

from django.contrib import admin

from modeling.models import ModelRun


@admin.register(ModelRun)
class ModelRunAdmin(admin.ModelAdmin):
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
    exclude = ("evaluation_json",)
    readonly_fields = [
        f.name for f in ModelRun._meta.get_fields() if f.concrete and f.name != "evaluation_json"
    ]

    def has_add_permission(self, request):
        return False

    def has_change_permission(self, request, obj=None):
        return False
