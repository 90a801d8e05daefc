"""REST endpoints of annotation (session-authenticated, CSRF-protected, OpenAPI-documented)."""

from collections.abc import Callable
from typing import Any

from django.http import Http404
from django.shortcuts import get_object_or_404
from django.urls import reverse
from drf_spectacular.utils import (
    OpenApiResponse,
    extend_schema,
    extend_schema_view,
    inline_serializer,
)
from rest_framework import serializers, status
from rest_framework.permissions import BasePermission
from rest_framework.request import Request
from rest_framework.response import Response

from annotator import cue_selectors, selectors, services
from annotator.models import Adjudication, Mention
from core.api_views import BoundedBodyAPIView
from core.roles import is_researcher
from modeling.engine.statuses import LINGUISTIC_STATUSES
from studies.access import study_check
from studies.models import Monologue, SceneObject, Study, Utterance
from studies.validators import integer_bounds

ERROR = inline_serializer("AnnotationError", {"detail": serializers.CharField()})

# Every value of a body that reaches a query or a row is held to its column's limits by the
# serializers below, so that the database never sees a number it cannot store (SQLite raises
# OverflowError on one) nor a string it refuses.

# More objects than any scene has; the body's size limit alone would allow tens of thousands.
MAX_LINKED_OBJECTS = 100


def _object_ids(**kwargs) -> serializers.ListField:
    """A list of scene object ids, each within the id column's range."""
    return serializers.ListField(
        child=serializers.IntegerField(**integer_bounds(SceneObject)),
        max_length=MAX_LINKED_OBJECTS,
        **kwargs,
    )


class SpanInputSerializer(serializers.Serializer):
    """A span of an utterance as the page sends it: its offsets and its words."""

    utterance = serializers.IntegerField(**integer_bounds(Utterance))
    # Offsets count code points, as Python's str and the exports do. A negative one is the
    # service's to refuse, with the span in its message; the column's top is checked here.
    start = serializers.IntegerField(
        max_value=integer_bounds(Mention, "start")["max_value"],
        help_text="Offset of the span's first character, in code points.",
    )
    end = serializers.IntegerField(
        max_value=integer_bounds(Mention, "end")["max_value"],
        help_text="Offset after the span's last character, in code points.",
    )
    # DRF's CharField refuses NUL and lone surrogates, which PostgreSQL cannot store.
    text = serializers.CharField(trim_whitespace=False, max_length=10_000)


class IsAnnotator(BasePermission):
    message = "Only annotators can annotate."

    def has_permission(self, request, view) -> bool:
        return selectors.user_is_annotator(request.user)


class IsResearcher(BasePermission):
    message = "Only researchers can do this."

    def has_permission(self, request, view) -> bool:
        return is_researcher(request.user)


def assigned_monologue_or_404(request: Request, pk: int) -> Monologue:
    """Return monologue pk when assigned to the user, else 404 (its existence stays hidden)."""
    monologue = get_object_or_404(
        Monologue.objects.select_related("study__annotation_settings"), pk=pk
    )
    if not selectors.monologue_is_assigned(annotator=request.user, monologue=monologue):
        raise Http404("No such monologue.")
    return monologue


def assigned_utterance_or_404(request: Request, pk: int) -> Utterance:
    """Return utterance pk when its monologue is assigned to the user, else 404."""
    utterance = get_object_or_404(
        Utterance.objects.select_related("monologue__study__annotation_settings"), pk=pk
    )
    if not selectors.monologue_is_assigned(annotator=request.user, monologue=utterance.monologue):
        raise Http404("No such utterance.")
    return utterance


class MentionOutputSerializer(serializers.ModelSerializer):
    utterance = serializers.IntegerField(source="utterance_id")
    objects = serializers.SerializerMethodField()

    class Meta:
        model = Mention
        fields = [
            "id",
            "utterance",
            "start",
            "end",
            "text",
            "is_topic",
            "note",
            "is_unsure",
            "suggested",
            "objects",
        ]

    def get_objects(self, mention: Mention) -> list[int]:
        # A service that just linked the objects leaves their ids on the mention.
        if hasattr(mention, "object_ids"):
            return mention.object_ids
        return sorted(obj.id for obj in mention.objects_linked.all())


class CueStateSerializer(serializers.Serializer):
    id = serializers.IntegerField()
    kind = serializers.IntegerField(source="kind_id")
    object = serializers.IntegerField(source="scene_object_id")
    start = serializers.FloatField(source="start_seconds")
    end = serializers.FloatField(source="end_seconds")


class MonologueStateSerializer(serializers.Serializer):
    state = serializers.CharField()
    can_undo = serializers.IntegerField()
    can_redo = serializers.IntegerField()
    mentions = MentionOutputSerializer(many=True)
    cues = CueStateSerializer(many=True, help_text="The user's own cues (gaze, gesture, …).")


def monologue_state(*, annotator, monologue: Monologue) -> dict[str, Any]:
    """Return the annotator's mentions and cues of monologue with submission and history state."""
    mentions = selectors.mentions_for_monologue(annotator=annotator, monologue=monologue)
    found = cue_selectors.cues_for_monologue(annotator=annotator, monologue=monologue)
    return {
        "state": selectors.submission_state(annotator=annotator, monologue=monologue),
        **selectors.history_state(annotator=annotator, monologue=monologue),
        "mentions": MentionOutputSerializer(mentions, many=True).data,
        "cues": CueStateSerializer(found, many=True).data,
    }


def next_monologue_link(*, annotator, monologue: Monologue) -> dict[str, str] | None:
    """Return the title and page address of the annotator's next monologue to do, if any."""
    found = selectors.next_monologue(annotator=annotator, monologue=monologue)
    if found is None:
        return None
    url = reverse("annotator:annotate", args=[monologue.study.slug, found.slug])
    return {"title": found.title, "url": url}


class MonologueMentionsApi(BoundedBodyAPIView):
    permission_classes = [IsAnnotator]

    @extend_schema(
        summary="The user's own mentions of a monologue, with its submission and undo state",
        responses={200: MonologueStateSerializer},
    )
    def get(self, request: Request, pk: int) -> Response:
        monologue = assigned_monologue_or_404(request, pk)
        return Response(monologue_state(annotator=request.user, monologue=monologue))


class MentionCreateApi(BoundedBodyAPIView):
    permission_classes = [IsAnnotator]

    class MentionCreateInputSerializer(SpanInputSerializer):
        objects = _object_ids(allow_empty=True)
        is_topic = serializers.BooleanField(default=False)
        suggested = serializers.BooleanField(
            default=False, help_text="The mention is an accepted suggestion."
        )

    class MentionChangeOutputSerializer(serializers.Serializer):
        mention = MentionOutputSerializer()
        can_undo = serializers.IntegerField()
        can_redo = serializers.IntegerField()

    @extend_schema(
        summary="Underline a span of an utterance and link it to scene objects",
        request=MentionCreateInputSerializer,
        responses={201: MentionChangeOutputSerializer, 400: ERROR, 404: ERROR},
    )
    def post(self, request: Request) -> Response:
        data = self.MentionCreateInputSerializer(data=request.data)
        data.is_valid(raise_exception=True)
        values = data.validated_data
        utterance = assigned_utterance_or_404(request, values["utterance"])
        mention = services.mention_create(
            annotator=request.user,
            utterance=utterance,
            start=values["start"],
            end=values["end"],
            text=values["text"],
            object_ids=values["objects"],
            is_topic=values["is_topic"],
            suggested=values["suggested"],
        )
        history = mention.history
        return Response(
            {"mention": MentionOutputSerializer(mention).data, **history},
            status=status.HTTP_201_CREATED,
        )


class MentionDetailApi(BoundedBodyAPIView):
    permission_classes = [IsAnnotator]

    class MentionUpdateInputSerializer(serializers.Serializer):
        objects = _object_ids(required=False)
        is_topic = serializers.BooleanField(required=False)
        note = serializers.CharField(
            required=False,
            allow_blank=True,
            trim_whitespace=False,
            max_length=services.NOTE_MAX_LENGTH,
            error_messages={"max_length": services.NOTE_TOO_LONG},
            help_text="The annotator's remark for the researcher (replaces the previous one).",
        )
        is_unsure = serializers.BooleanField(required=False)

    def _own(self, request: Request, pk: int) -> Mention:
        # Another annotator's mention is reported as missing, so blindness leaks nothing; so is
        # one of a monologue no longer assigned to the user, which the services refuse.
        mention = get_object_or_404(
            Mention.objects.select_related("utterance__monologue__study__annotation_settings"),
            pk=pk,
            annotator=request.user,
        )
        monologue = mention.utterance.monologue
        if not selectors.monologue_is_assigned(annotator=request.user, monologue=monologue):
            raise Http404("No such mention.")
        return mention

    @extend_schema(
        summary="Relink a mention, set its topic or unsure flag, and/or replace its note",
        request=MentionUpdateInputSerializer,
        responses={200: MentionCreateApi.MentionChangeOutputSerializer, 400: ERROR, 404: ERROR},
    )
    def patch(self, request: Request, pk: int) -> Response:
        mention = self._own(request, pk)
        data = self.MentionUpdateInputSerializer(data=request.data)
        data.is_valid(raise_exception=True)
        values = data.validated_data
        mention = services.mention_update(
            annotator=request.user,
            mention=mention,
            object_ids=values.get("objects"),
            is_topic=values.get("is_topic"),
            note=values.get("note"),
            is_unsure=values.get("is_unsure"),
        )
        history = selectors.history_state(
            annotator=request.user, monologue=mention.utterance.monologue
        )
        return Response({"mention": MentionOutputSerializer(mention).data, **history})

    @extend_schema(
        summary="Delete a mention", responses={204: OpenApiResponse(), 400: ERROR, 404: ERROR}
    )
    def delete(self, request: Request, pk: int) -> Response:
        mention = self._own(request, pk)
        services.mention_delete(annotator=request.user, mention=mention)
        return Response(status=status.HTTP_204_NO_CONTENT)


class MonologueHistoryStepApi(BoundedBodyAPIView):
    # Undo and redo differ only in the service taking the step (no docstring: the schema would
    # show it as both operations' description).
    permission_classes = [IsAnnotator]
    step: Callable[..., object]

    def post(self, request: Request, pk: int) -> Response:
        monologue = assigned_monologue_or_404(request, pk)
        self.step(annotator=request.user, monologue=monologue)
        return Response(monologue_state(annotator=request.user, monologue=monologue))


def _history_step_schema(summary: str):
    """Document a history step's post under summary."""
    return extend_schema_view(
        post=extend_schema(
            summary=summary,
            request=None,
            responses={200: MonologueStateSerializer, 400: ERROR, 404: ERROR},
        )
    )


@_history_step_schema("Undo the user's latest change to the monologue (survives reloads)")
class MonologueUndoApi(MonologueHistoryStepApi):
    step = staticmethod(services.action_undo)


@_history_step_schema("Redo the user's latest undone change to the monologue")
class MonologueRedoApi(MonologueHistoryStepApi):
    step = staticmethod(services.action_redo)


class SuggestionSerializer(serializers.Serializer):
    utterance = serializers.IntegerField()
    start = serializers.IntegerField(help_text="Offset of the first character, in code points.")
    end = serializers.IntegerField(help_text="Offset after the last character, in code points.")
    text = serializers.CharField()
    objects = serializers.ListField(child=serializers.IntegerField())
    score = serializers.FloatField()
    source = serializers.ChoiceField(choices=["yours", "alias", "label"])


class MonologueSuggestionsApi(BoundedBodyAPIView):
    permission_classes = [IsAnnotator]

    class SuggestionsQuerySerializer(serializers.Serializer):
        utterance = serializers.IntegerField(required=False, **integer_bounds(Utterance))

    @extend_schema(
        summary="Likely mentions of the monologue's utterances, from the user's own links only",
        parameters=[SuggestionsQuerySerializer],
        responses={
            200: inline_serializer(
                "Suggestions",
                {
                    "enabled": serializers.BooleanField(),
                    "suggestions": SuggestionSerializer(many=True),
                },
            ),
            400: ERROR,
            404: ERROR,
        },
    )
    def get(self, request: Request, pk: int) -> Response:
        monologue = assigned_monologue_or_404(request, pk)
        query = self.SuggestionsQuerySerializer(data=request.query_params)
        query.is_valid(raise_exception=True)
        found = selectors.suggestions_for_monologue(
            annotator=request.user,
            monologue=monologue,
            utterance_id=query.validated_data.get("utterance"),
        )
        enabled = selectors.annotation_settings_for(study=monologue.study).suggestions
        flat = [item for items in found.values() for item in items]
        return Response({"enabled": enabled, "suggestions": flat})


class SuggestionRejectApi(BoundedBodyAPIView):
    permission_classes = [IsAnnotator]

    class RejectInputSerializer(SpanInputSerializer):
        pass

    @extend_schema(
        summary="Reject a suggested span: it is not suggested to the user again",
        request=RejectInputSerializer,
        responses={204: OpenApiResponse(), 400: ERROR, 404: ERROR},
    )
    def post(self, request: Request) -> Response:
        data = self.RejectInputSerializer(data=request.data)
        data.is_valid(raise_exception=True)
        values = data.validated_data
        utterance = assigned_utterance_or_404(request, values["utterance"])
        services.suggestion_reject(
            annotator=request.user,
            utterance=utterance,
            start=values["start"],
            end=values["end"],
            text=values["text"],
        )
        return Response(status=status.HTTP_204_NO_CONTENT)


class SubmissionChecksSerializer(serializers.Serializer):
    max_topics = serializers.IntegerField()
    missing_topic = serializers.ListField(child=serializers.DictField())
    too_many_topics = serializers.ListField(child=serializers.DictField())


class MonologueChecksApi(BoundedBodyAPIView):
    permission_classes = [IsAnnotator]

    @extend_schema(
        summary="Utterances with mentions but no topic, and with too many topics",
        responses={200: SubmissionChecksSerializer, 404: ERROR},
    )
    def get(self, request: Request, pk: int) -> Response:
        monologue = assigned_monologue_or_404(request, pk)
        return Response(selectors.submission_checks(annotator=request.user, monologue=monologue))


class MonologueSubmitApi(BoundedBodyAPIView):
    permission_classes = [IsAnnotator]

    class SubmittedStateSerializer(MonologueStateSerializer):
        next = inline_serializer(
            "NextMonologue",
            {"title": serializers.CharField(), "url": serializers.CharField()},
            allow_null=True,
            help_text="The annotator's next monologue still to submit; null when none is left.",
        )

    @extend_schema(
        summary="Submit the monologue (read-only until a researcher reopens it)",
        request=None,
        responses={200: SubmittedStateSerializer, 400: ERROR, 404: ERROR},
    )
    def post(self, request: Request, pk: int) -> Response:
        monologue = assigned_monologue_or_404(request, pk)
        services.submission_submit(annotator=request.user, monologue=monologue)
        return Response(
            {
                **monologue_state(annotator=request.user, monologue=monologue),
                "next": next_monologue_link(annotator=request.user, monologue=monologue),
            }
        )


class AdjudicationApi(BoundedBodyAPIView):
    permission_classes = [IsResearcher]

    class AdjudicationInputSerializer(serializers.Serializer):
        monologue = serializers.SlugField(max_length=Monologue._meta.get_field("slug").max_length)
        utterance = serializers.IntegerField(
            **{**integer_bounds(Utterance, "order"), "min_value": 1}
        )
        object = serializers.SlugField(max_length=SceneObject._meta.get_field("slug").max_length)
        status = serializers.ChoiceField(choices=["", *LINGUISTIC_STATUSES], allow_blank=True)
        note = serializers.CharField(
            required=False,
            allow_blank=True,
            max_length=Adjudication._meta.get_field("note").max_length,
        )

    class AdjudicationOutputSerializer(serializers.Serializer):
        monologue = serializers.CharField()
        utterance = serializers.IntegerField()
        object = serializers.CharField()
        status = serializers.CharField()
        decided_by = serializers.CharField()
        decided_at = serializers.DateTimeField()

    @extend_schema(
        summary="Set (or, with an empty status, withdraw) the gold status of an item",
        request=AdjudicationInputSerializer,
        responses={201: AdjudicationOutputSerializer, 400: ERROR, 404: ERROR},
    )
    def post(self, request: Request, slug: str) -> Response:
        study_check(request.user, slug, write=True)
        study = get_object_or_404(Study, slug=slug)
        data = self.AdjudicationInputSerializer(data=request.data)
        data.is_valid(raise_exception=True)
        values = data.validated_data
        utterance = get_object_or_404(
            Utterance,
            monologue__study=study,
            monologue__slug=values["monologue"],
            order=values["utterance"],
        )
        scene_object = get_object_or_404(SceneObject, study=study, slug=values["object"])
        decision = services.adjudication_set(
            utterance=utterance,
            scene_object=scene_object,
            status=values["status"],
            user=request.user,
            note=values.get("note", ""),
        )
        return Response(
            {
                "monologue": values["monologue"],
                "utterance": values["utterance"],
                "object": values["object"],
                "status": decision.status,
                "decided_by": request.user.get_username(),
                "decided_at": decision.decided_at,
            },
            status=status.HTTP_201_CREATED,
        )


class AgreementApi(BoundedBodyAPIView):
    permission_classes = [IsResearcher]

    @extend_schema(
        summary="Fleiss' kappa (overall, per category, per object) and pairwise Cohen's kappa",
        responses={200: inline_serializer("Agreement", {"available": serializers.BooleanField()})},
    )
    def get(self, request: Request, slug: str) -> Response:
        study_check(request.user, slug, write=False)
        study = get_object_or_404(Study, slug=slug)
        return Response(selectors.agreement_summary(study=study))
