"""REST endpoints of the cue layer: one's own cues of a monologue (blind like mentions)."""

from django.http import Http404
from django.shortcuts import get_object_or_404
from drf_spectacular.utils import OpenApiResponse, extend_schema
from rest_framework import serializers, status
from rest_framework.request import Request
from rest_framework.response import Response

from annotator import cue_selectors, cues, selectors
from annotator.api import ERROR, IsAnnotator, assigned_monologue_or_404
from annotator.api import CueStateSerializer as CueOutputSerializer
from annotator.models import Cue, CueKind
from core.api_views import BoundedBodyAPIView
from studies.models import SceneObject
from studies.validators import integer_bounds

# Longer than any recording a study holds; keeps the floats the database stores finite.
MAX_SECONDS = 24 * 3600.0


def _seconds(**kwargs) -> serializers.FloatField:
    """A time in the recording, in seconds; the service checks it against the recording."""
    return serializers.FloatField(min_value=-MAX_SECONDS, max_value=MAX_SECONDS, **kwargs)


class CueInputSerializer(serializers.Serializer):
    kind = serializers.IntegerField(**integer_bounds(CueKind))
    object = serializers.IntegerField(**integer_bounds(SceneObject))
    start = _seconds(help_text="Where the cue starts, in seconds of the monologue's recording.")
    end = _seconds(help_text="Where the cue ends (after its last moment), in seconds.")


class CueChangeOutputSerializer(serializers.Serializer):
    cue = CueOutputSerializer()
    can_undo = serializers.IntegerField()
    can_redo = serializers.IntegerField()


class MonologueCuesApi(BoundedBodyAPIView):
    permission_classes = [IsAnnotator]

    @extend_schema(
        summary="The user's own cues of a monologue",
        responses={200: CueOutputSerializer(many=True), 404: ERROR},
    )
    def get(self, request: Request, pk: int) -> Response:
        monologue = assigned_monologue_or_404(request, pk)
        found = cue_selectors.cues_for_monologue(annotator=request.user, monologue=monologue)
        return Response(CueOutputSerializer(found, many=True).data)

    @extend_schema(
        summary="Mark an interval of the recording as a cue (gaze, gesture, …) at an object",
        request=CueInputSerializer,
        responses={201: CueChangeOutputSerializer, 400: ERROR, 403: ERROR, 404: ERROR},
    )
    def post(self, request: Request, pk: int) -> Response:
        monologue = assigned_monologue_or_404(request, pk)
        data = CueInputSerializer(data=request.data)
        data.is_valid(raise_exception=True)
        values = data.validated_data
        cue = cues.cue_create(
            annotator=request.user,
            monologue=monologue,
            kind_id=values["kind"],
            object_id=values["object"],
            start=values["start"],
            end=values["end"],
        )
        return Response(
            {"cue": CueOutputSerializer(cue).data, **cue.history}, status=status.HTTP_201_CREATED
        )


class CueDetailApi(BoundedBodyAPIView):
    permission_classes = [IsAnnotator]

    class CueUpdateInputSerializer(serializers.Serializer):
        kind = serializers.IntegerField(required=False, **integer_bounds(CueKind))
        object = serializers.IntegerField(required=False, **integer_bounds(SceneObject))
        start = _seconds(required=False)
        end = _seconds(required=False)

    def _own(self, request: Request, pk: int) -> Cue:
        # Another annotator's cue (or an imported one) is reported as missing, as mentions are.
        cue = get_object_or_404(
            Cue.objects.select_related("source__monologue__study__annotation_settings"),
            pk=pk,
            source__annotator=request.user,
        )
        monologue = cue.source.monologue
        if not selectors.monologue_is_assigned(annotator=request.user, monologue=monologue):
            raise Http404("No such cue.")
        return cue

    @extend_schema(
        summary="Change a cue's kind, object or times",
        request=CueUpdateInputSerializer,
        responses={200: CueChangeOutputSerializer, 400: ERROR, 403: ERROR, 404: ERROR},
    )
    def patch(self, request: Request, pk: int) -> Response:
        cue = self._own(request, pk)
        data = self.CueUpdateInputSerializer(data=request.data)
        data.is_valid(raise_exception=True)
        values = data.validated_data
        cue = cues.cue_update(
            annotator=request.user,
            cue=cue,
            kind_id=values.get("kind"),
            object_id=values.get("object"),
            start=values.get("start"),
            end=values.get("end"),
        )
        history = selectors.history_state(annotator=request.user, monologue=cue.source.monologue)
        return Response({"cue": CueOutputSerializer(cue).data, **history})

    @extend_schema(
        summary="Delete a cue", responses={204: OpenApiResponse(), 400: ERROR, 404: ERROR}
    )
    def delete(self, request: Request, pk: int) -> Response:
        cue = self._own(request, pk)
        cues.cue_delete(annotator=request.user, cue=cue)
        return Response(status=status.HTTP_204_NO_CONTENT)
