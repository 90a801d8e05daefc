"""The cognitive-status API a robot calls: one stateless observe step of a run's trained filter."""

from drf_spectacular.extensions import OpenApiAuthenticationExtension
from drf_spectacular.plumbing import build_bearer_security_scheme_object
from drf_spectacular.utils import OpenApiExample, extend_schema, inline_serializer
from rest_framework import exceptions, serializers, status
from rest_framework.authentication import SessionAuthentication
from rest_framework.authtoken.models import Token
from rest_framework.response import Response

from core.api_views import BoundedBodyAPIView
from core.authentication import RoleTokenAuthentication
from core.roles import IsResearcherOrRobot, is_robot
from modeling import selectors
from modeling.engine.form_models import MAX_STEPS_SINCE
from modeling.engine.forms import FORMS
from modeling.engine.statuses import COGNITIVE_STATUSES
from modeling.models import ModelRun
from modeling.robot import engine_observe
from studies.access import studies_for
from studies.validators import integer_bounds

REQUEST_EXAMPLE = {
    "run": 1,
    "beliefs": None,
    "utterance": {"tube-1": "T", "box": [0.2, 0.8, 0.0], "holder-1": {"N": 0.5, "M": 0.5}},
}
NEXT_EXAMPLE = {
    "run": 1,
    "beliefs": {"tube-1": [0.62, 0.3, 0.08], "box": [0.1, 0.55, 0.35]},
    "steps_since_mention": {"tube-1": 1, "box": 1},
    "utterance": {"box": "M"},
}
CUES_EXAMPLE = {
    "run": 1,
    "beliefs": None,
    "utterance": {"tube-1": "T"},
    "cues": {"box": "gaze", "holder-1": [0.5, 0.0, 0.5]},
}
RESPONSE_EXAMPLE = {
    "run": 1,
    "beliefs": {"tube-1": [0.62, 0.30, 0.08], "box": [0.10, 0.55, 0.35]},
    "status": {"tube-1": "I", "box": "A"},
    "referring_form": {"tube-1": "it", "box": "that"},
    "form": {"tube-1": "it", "box": "the_N"},
    "steps_since_mention": {"tube-1": 2, "box": 1},
}


RUN_IDS = integer_bounds(ModelRun)


def _is_run_id(value: object) -> bool:
    """Whether value is an int the run id column can hold (a larger one overflows SQLite)."""
    return type(value) is int and RUN_IDS["min_value"] <= value <= RUN_IDS["max_value"]


def _flat_errors(where: str, errors: object) -> list[tuple[str, object]]:
    """Return a serializer's (possibly nested, per key) errors as (place, message) pairs."""
    if isinstance(errors, dict):
        return [
            pair
            for key, inner in errors.items()
            for pair in _flat_errors(f"{where}[{str(key)!r}]", inner)
        ]
    return [(where, message) for message in (errors if isinstance(errors, list) else [errors])]


class RobotTokenAuthentication(RoleTokenAuthentication):
    """Authenticate a DRF token, and read the run the call names in the same query once safe.

    The body is read only for a key that has authenticated in this process before: any other
    key is looked up on its own first, so that a bogus or missing token is a 401 whatever the
    body holds, without the body being read. A robot's second and later calls, the steady
    state, read token and run in one query.
    """

    # Keys (by hash) that authenticated in this process: only a hint that reading the body
    # before the query is safe. The query checks the key on every call, so a revoked key is
    # refused at once (and forgotten). Bounded, so that it cannot grow with the calls.
    known_keys: set[int] = set()
    KNOWN_KEYS_MAX = 10_000

    def authenticate(self, request):
        self.request = request
        self.body_problem = None
        return super().authenticate(request)

    def authenticate_credentials(self, key):
        # Only a call that carries a token gets here: without one, a missing credential is
        # reported before anything in the body.
        try:
            user, token = super().authenticate_credentials(key)
        except exceptions.AuthenticationFailed:
            self.known_keys.discard(hash(key))
            raise
        if self.body_problem is not None:
            raise self.body_problem  # the body's own 400, 413 or 415, now that the key is good
        if len(self.known_keys) >= self.KNOWN_KEYS_MAX:
            self.known_keys.clear()
        self.known_keys.add(hash(key))
        return user, token

    def token_for(self, key: str) -> Token | None:
        run = None
        if hash(key) in self.known_keys:
            try:
                data = self.request.data
            except exceptions.APIException as problem:
                self.body_problem = problem
            else:
                run = data.get("run") if isinstance(data, dict) else None
        if not _is_run_id(run):
            run = None  # the serializer says what is wrong with it, after authentication
        return selectors.token_with_robot_run(key=key, run=run)


class RobotTokenScheme(OpenApiAuthenticationExtension):
    """Document RobotTokenAuthentication: the same header as every other token."""

    target_class = RobotTokenAuthentication
    name = "robotTokenAuth"  # a second class may not share DRF's tokenAuth component

    def get_security_definition(self, auto_schema):
        return build_bearer_security_scheme_object(
            header_name="Authorization", token_prefix=self.target.keyword
        )


class ObserveApi(BoundedBodyAPIView):
    """Update objects' cognitive-status beliefs with one utterance's linguistic statuses."""

    # Token first: its WWW-Authenticate header makes a missing credential a 401, not a 403.
    authentication_classes = [RobotTokenAuthentication, SessionAuthentication]
    permission_classes = [IsResearcherOrRobot]

    class InputSerializer(serializers.Serializer):
        run = serializers.IntegerField(**RUN_IDS, help_text="Id of a finished model run.")
        beliefs = serializers.DictField(
            allow_null=True,
            required=False,
            help_text=(
                'Current belief per object, [pI, pA, pF] or {"I": .., "A": .., "F": ..}; '
                "null or absent to start with every object the run was trained on at the prior."
            ),
        )
        utterance = serializers.DictField(
            allow_empty=True,
            help_text=(
                'Linguistic status per object the utterance refers to: "N", "M" or "T", '
                '[pN, pM, pT] or {"N": .., "M": .., "T": ..}; objects left out are N.'
            ),
        )
        steps_since_mention = serializers.DictField(
            child=serializers.IntegerField(min_value=1, max_value=MAX_STEPS_SINCE),
            allow_null=True,
            required=False,
            help_text=(
                "Steps since each object was last mentioned, as the previous answer gave them "
                f"(1..{MAX_STEPS_SINCE}); objects left out count as never mentioned "
                f"({MAX_STEPS_SINCE}). Read only by runs with a form tree."
            ),
        )
        cues = serializers.DictField(
            allow_null=True,
            required=False,
            help_text=(
                "Where the speaker looked or pointed during the utterance, per object: "
                '"none", "gaze" or "gesture", [p_none, p_gaze, p_gesture] or '
                '{"none": .., "gaze": .., "gesture": ..}; objects left out had none. Only for '
                "runs of a study with cues (their table with cues is then used); absent, the "
                "run's linguistic-only table is used."
            ),
        )
        prior = serializers.ChoiceField(
            choices=["uniform", "informed"],
            default="uniform",
            help_text="Prior of newly tracked objects: uniform (U-model) or informed (I-model).",
        )

    class OutputSerializer(serializers.Serializer):
        run = serializers.IntegerField()
        beliefs = serializers.DictField(child=serializers.ListField(child=serializers.FloatField()))
        status = serializers.DictField(
            child=serializers.ChoiceField(choices=list(COGNITIVE_STATUSES))
        )
        referring_form = serializers.DictField(child=serializers.CharField())
        form = serializers.DictField(
            child=serializers.ChoiceField(choices=list(FORMS)),
            required=False,
            help_text="The form the study's form tree (rfs_tree, fitted on all its counted "
            "expressions) chooses for each object; only for runs of a study with forms.",
        )
        steps_since_mention = serializers.DictField(
            child=serializers.IntegerField(),
            required=False,
            help_text="Steps since each object was last mentioned, to send with the next "
            "utterance; only with form.",
        )

    @extend_schema(
        operation_id="engine_observe",
        summary="One observe step of the Cognitive Status Filter (stateless)",
        description=(
            "Send the run, the objects' current beliefs (or null to start) and one utterance's "
            "linguistic status per object; get the new beliefs, each object's most probable "
            "status (I in focus, A activated, F familiar) and the Givenness-Hierarchy referring "
            "form it licenses; for a run of a study with referring forms also the form its "
            "trained form tree chooses (`form`: it, this, that, this_N, that_N, the_N, a_N, "
            "other) and the steps since each object's last mention. Nothing is stored, so the "
            "robot keeps the beliefs (and steps_since_mention) and sends them with the next "
            "utterance. A run of a study with gaze and gesture cues also takes `cues`, where "
            "the speaker looked or pointed during the utterance, and then uses its table with "
            "cues (protocol 3, step 23). Machine clients authenticate with a DRF token "
            "(`Authorization: Token <key>`) of a robot account or a researcher, which "
            "researchers create on their Tokens page (/tokens/)."
        ),
        request=InputSerializer,
        responses={
            200: OutputSerializer,
            400: inline_serializer(
                "ObserveProblems",
                {"detail": serializers.CharField(), "problems": serializers.ListField()},
            ),
            401: inline_serializer("ObserveUnauthorised", {"detail": serializers.CharField()}),
            404: inline_serializer("ObserveNoRun", {"detail": serializers.CharField()}),
        },
        examples=[
            OpenApiExample("First utterance", value=REQUEST_EXAMPLE, request_only=True),
            OpenApiExample("Next utterance", value=NEXT_EXAMPLE, request_only=True),
            OpenApiExample("With cues", value=CUES_EXAMPLE, request_only=True),
            OpenApiExample("Answer", value=RESPONSE_EXAMPLE, response_only=True),
        ],
        tags=["engine"],
    )
    def post(self, request):
        serializer = self.InputSerializer(data=request.data)
        if not serializer.is_valid():
            problems = [
                f"{where}: {message}"
                for field, messages in serializer.errors.items()
                for where, message in _flat_errors(field, messages)
            ]
            return Response(
                {"detail": "Invalid request.", "problems": problems},
                status=status.HTTP_400_BAD_REQUEST,
            )
        data = serializer.validated_data
        run = (
            request.auth.robot_run  # read with the token
            if hasattr(request.auth, "robot_run")
            else selectors.model_run_for_robot(pk=data["run"])
        )
        # A researcher observes with the runs of their own studies only; a robot account is no
        # study's member and may use every finished run.
        if (
            run is not None
            and not is_robot(request.user)
            and not ModelRun.objects.filter(pk=run.pk, study__in=studies_for(request.user)).exists()
        ):
            run = None
        if run is None:
            return Response(
                {"detail": f"No finished model run {data['run']}."},
                status=status.HTTP_404_NOT_FOUND,
            )
        result = engine_observe(
            run=run,
            beliefs=data.get("beliefs"),
            utterance=data["utterance"],
            prior=data["prior"],
            steps_since_mention=data.get("steps_since_mention"),
            cues=data.get("cues"),
        )
        return Response({"run": run.pk, **result})
