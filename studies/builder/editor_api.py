"""The JSON endpoint the hotspot editor saves each finished edit to."""

from django.http import Http404
from drf_spectacular.utils import extend_schema, inline_serializer
from rest_framework import serializers
from rest_framework.permissions import BasePermission
from rest_framework.request import Request
from rest_framework.response import Response

from core.api_views import BoundedBodyAPIView
from core.roles import is_researcher
from studies import objects as object_services
from studies.access import studies_for, study_check
from studies.models import SceneObject

# More vertices than anyone draws by hand; the body's size limit alone would allow thousands.
MAX_VERTICES = 500

ERROR = inline_serializer("HotspotError", {"detail": serializers.CharField()})


class IsResearcher(BasePermission):
    message = "Only researchers can edit hotspots."

    def has_permission(self, request, view) -> bool:
        return is_researcher(request.user)


class PolygonInputSerializer(serializers.Serializer):
    polygon = serializers.JSONField(help_text="[[x, y], ...], at least 3 points, each 0..1.")

    def validate_polygon(self, value):
        if isinstance(value, list) and len(value) > MAX_VERTICES:
            raise serializers.ValidationError(f"at most {MAX_VERTICES} points, not {len(value)}")
        return value


class ObjectOutputSerializer(serializers.ModelSerializer):
    class Meta:
        model = SceneObject
        fields = ["id", "slug", "label", "colour", "order", "polygon"]


# What a save reads of each of the study's objects; the scene's width and height follow.
_FIELDS = ("id", "study_id", "slug", "label", "colour", "order", "polygon")
_LABEL, _POLYGON = _FIELDS.index("label"), _FIELDS.index("polygon")


class ObjectPolygonApi(BoundedBodyAPIView):
    permission_classes = [IsResearcher]

    @extend_schema(
        summary="Store a scene object's hotspot polygon; answer it with the scene's warnings",
        request=PolygonInputSerializer,
        responses={
            200: inline_serializer(
                "HotspotSaved",
                {
                    "object": ObjectOutputSerializer(),
                    "hotspot_warnings": serializers.ListField(child=serializers.CharField()),
                },
            ),
            400: ERROR,
            404: ERROR,
        },
    )
    def post(self, request: Request, slug: str, pk: int) -> Response:
        # One query reads, as plain values, the columns the answer and the warnings need: the
        # study's objects (labels and shapes) and the scene's size, if the user may change it.
        # Model instances of every object, its study and its scene cost more than the save.
        rows = list(
            SceneObject.objects.filter(
                study__slug=slug, study__in=studies_for(request.user, write=True)
            )
            .order_by("order")
            .values_list(*_FIELDS, "study__scene__width", "study__scene__height")
        )
        row = next((row for row in rows if row[0] == pk), None)
        if row is None:
            study_check(request.user, slug, write=True)  # 404 or 403 for a study not theirs
            raise Http404("No such object in this study.")
        scene_object = SceneObject.from_db(SceneObject.objects.db, _FIELDS, row[: len(_FIELDS)])
        data = PolygonInputSerializer(data=request.data)
        data.is_valid(raise_exception=True)
        saved = object_services.object_polygon_set(
            scene_object=scene_object, user=request.user, polygon=data.validated_data["polygon"]
        )
        return Response(
            {
                # The fields of ObjectOutputSerializer, without building one per save.
                "object": {
                    "id": saved.pk,
                    "slug": saved.slug,
                    "label": saved.label,
                    "colour": saved.colour,
                    "order": saved.order,
                    "polygon": saved.polygon,
                },
                "hotspot_warnings": object_services.shapes_hotspot_warnings(
                    shapes=[
                        (other[_LABEL], saved.polygon if other[0] == pk else other[_POLYGON])
                        for other in rows
                    ],
                    width=row[-2],
                    height=row[-1],
                ),
            }
        )
