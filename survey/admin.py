"""Admin for the survey: per-study settings, exclusion groups, cells and participants."""

from django import forms
from django.contrib import admin
from django.db import models

from studies.access import StudyScopedAdmin
from survey.models import (
    Answer,
    Cell,
    DeclineCount,
    ExclusionGroup,
    Participant,
    ScreenTrial,
    SurveySettings,
)
from survey.services.cells import cells_sync
from survey.services.screening import screen_stimuli_ensure


@admin.register(SurveySettings)
class SurveySettingsAdmin(StudyScopedAdmin, admin.ModelAdmin):
    # Completion URLs are https; a bare host typed in the admin means https too.
    formfield_overrides = {
        models.URLField: {"form_class": forms.URLField, "assume_scheme": "https"}
    }
    list_display = [
        "study",
        "target_per_cell",
        "reservation_minutes",
        "memorise_seconds",
        "replay_policy",
        "audio_check",
        "none_option",
        "counterbalance_order",
        "exclusion_group",
    ]
    fieldsets = [
        (None, {"fields": ["study", "target_per_cell", "reservation_minutes", "exclusion_group"]}),
        (
            "Procedure",
            {
                "fields": [
                    "memorise_seconds",
                    "replay_policy",
                    "audio_check",
                    "none_option",
                    "counterbalance_order",
                ]
            },
        ),
        (
            "Platforms",
            {
                "fields": [
                    "prolific_completion_url",
                    "prolific_code_valid",
                    "prolific_code_excluded",
                    "prolific_code_technical",
                    "prolific_code_screened_out",
                    "mturk_mode",
                ]
            },
        ),
    ]

    def save_model(self, request, obj, form, change):
        """Save, then rebuild the cells from the study's current monologues and audio."""
        super().save_model(request, obj, form, change)
        cells = cells_sync(study=obj.study)
        screen_stimuli_ensure(study=obj.study)
        self.message_user(request, f"{len(cells)} condition cells are active.")


@admin.register(ExclusionGroup)
class ExclusionGroupAdmin(admin.ModelAdmin):
    list_display = ["name", "description"]


@admin.register(Cell)
class CellAdmin(StudyScopedAdmin, admin.ModelAdmin):
    list_display = ["__str__", "study", "active", "audio_seconds"]
    list_filter = ["study", "active"]
    readonly_fields = ["study", "monologue", "prefix", "question_order", "audio_seconds"]


class AnswerInline(admin.TabularInline):
    model = Answer
    extra = 0
    can_delete = False
    readonly_fields = ["question", "chosen", "none_chosen", "answered_at", "seconds_taken"]


class ScreenTrialInline(admin.TabularInline):
    model = ScreenTrial
    extra = 0
    can_delete = False
    fields = ["screen", "position", "answer", "correct", "answered_at", "seconds_taken"]
    readonly_fields = fields


@admin.register(Participant)
class ParticipantAdmin(StudyScopedAdmin, admin.ModelAdmin):
    list_display = [
        "pk",
        "study",
        "platform",
        "worker_id",
        "state",
        "cell",
        "attention_passed",
        "is_test",
        "is_simulated",
        "is_imported",
        "completion_code",
    ]
    list_filter = ["study", "platform", "state", "is_test", "is_simulated", "is_imported"]
    # Each row names its study and its cell's monologue: read them with the page, not per row.
    list_select_related = ["study", "cell__monologue"]
    search_fields = ["worker_id", "completion_code"]
    inlines = [AnswerInline, ScreenTrialInline]
    readonly_fields = [f.name for f in Participant._meta.fields if f.name not in {"id"}]


admin.site.register(DeclineCount)
