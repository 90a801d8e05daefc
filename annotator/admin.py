"""Admin views of annotation data, for looking things up (the pages are the way to edit)."""

from django.contrib import admin

from annotator.models import (
    Adjudication,
    AnnotationSettings,
    Assignment,
    Mention,
    MentionAction,
    Submission,
)
from studies.access import StudyScopedAdmin


@admin.register(AnnotationSettings)
class AnnotationSettingsAdmin(StudyScopedAdmin, admin.ModelAdmin):
    list_display = ["study", "max_topics", "assignment_mode"]


@admin.register(Assignment)
class AssignmentAdmin(StudyScopedAdmin, admin.ModelAdmin):
    study_path = "monologue__study"
    list_display = ["monologue", "annotator", "created_at"]
    list_filter = ["monologue__study"]


@admin.register(Mention)
class MentionAdmin(StudyScopedAdmin, admin.ModelAdmin):
    study_path = "utterance__monologue__study"
    list_display = ["text", "utterance", "annotator", "start", "end", "is_topic", "is_unsure"]
    list_filter = ["utterance__monologue__study", "annotator", "is_topic", "is_unsure"]
    search_fields = ["text", "note"]
    readonly_fields = ["created_at", "updated_at"]


@admin.register(Submission)
class SubmissionAdmin(StudyScopedAdmin, admin.ModelAdmin):
    study_path = "monologue__study"
    list_display = ["monologue", "annotator", "state", "submitted_at", "reopened_at"]
    list_filter = ["state", "monologue__study"]


@admin.register(Adjudication)
class AdjudicationAdmin(StudyScopedAdmin, admin.ModelAdmin):
    study_path = "utterance__monologue__study"
    list_display = ["utterance", "scene_object", "status", "is_current", "decided_by", "decided_at"]
    list_filter = ["is_current", "status", "utterance__monologue__study"]


@admin.register(MentionAction)
class MentionActionAdmin(StudyScopedAdmin, admin.ModelAdmin):
    study_path = "monologue__study"
    list_display = ["monologue", "annotator", "seq", "kind", "undone", "created_at"]
    list_filter = ["kind", "undone"]
