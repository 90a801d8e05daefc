"""Who may open what: every URL the resolver knows, answered for every role as its rule says.

The table RULES names every URL of the project. A URL without a rule fails
test_every_url_has_an_access_rule: add one (an access profile below, the method to call it with,
and which statuses count as "let through"), so nobody's new page is open by accident.
"""

from collections.abc import Callable
from dataclasses import dataclass, field
from types import ModuleType

import pytest
from django.contrib.auth.models import Group, User
from django.test import Client
from django.urls import URLPattern, URLResolver, get_resolver, path, resolve, reverse
from rest_framework.authtoken.models import Token

from annotator.cues import cue_kinds_ensure
from annotator.models import Cue, CueSource, Mention
from core.roles import ROBOT
from core.tokens import robot_create
from modeling.models import ModelRun, StudyPlan
from studies.memberships import ANALYST as ANALYST_ROLE
from studies.memberships import COLLABORATOR, membership_add
from studies.models import ImportJob
from survey.models import Participant
from survey.signatures import withdrawal_sign
from survey.views.participation import step_url
from tests.factories import AnnotatorFactory, ResearcherFactory, UserFactory

pytestmark = pytest.mark.django_db

# The roles a request can come with. The researcher is a collaborator on the demo study; the
# analyst reads it only; "another researcher's study" is a researcher who is no member of it.
ANONYMOUS, NO_ROLE, ANNOTATOR, RESEARCHER, ROBOT_TOKEN, SUPERUSER, ANALYST, OTHERS_STUDY = (
    "anonymous",
    "no-role",
    "annotator",
    "researcher",
    "robot-token",
    "superuser",
    "analyst",
    "another researcher's study",
)
ROLES = (ANONYMOUS, NO_ROLE, ANNOTATOR, RESEARCHER, ROBOT_TOKEN, SUPERUSER, ANALYST, OTHERS_STUDY)

# The classes of answer.
OK = "let through"  # the view answered: a status of the rule's `ok`
LOGIN = "sent to log in"  # 302 to the login page
REFUSED = "refused with the 403 page"  # names who is signed in and the role the page needs
FORBIDDEN = "403"  # any 403 (the admin's own refusals, DRF's JSON)
UNAUTHENTICATED = "401"  # DRF: no credential, with a WWW-Authenticate header
ADMIN_LOGIN = "sent to the admin's log-in"
NOT_FOUND = "404"  # a study (or import) the user may not see: its existence is not revealed

# What a URL does with the study (or import) it names, which the analyst and
# another-researcher columns follow; None: a URL of no study, where both are researchers.
READ = "reads the study"  # analysts too
WRITE = "changes the study"  # owner and collaborators only: the analyst is refused
OWN = "the researcher's own"  # an import: only who started it follows it

# Access profiles: the class of answer each role gets.
PUBLIC = dict.fromkeys(ROLES, OK)
SIGNED_IN = {**dict.fromkeys(ROLES, OK), ANONYMOUS: LOGIN, ROBOT_TOKEN: LOGIN}
RESEARCHER_PAGE = {
    ANONYMOUS: LOGIN,
    NO_ROLE: REFUSED,
    ANNOTATOR: REFUSED,
    RESEARCHER: OK,
    ROBOT_TOKEN: LOGIN,  # pages take no token: a robot is anonymous there
    SUPERUSER: OK,
}
ANNOTATOR_PAGE = {**RESEARCHER_PAGE, ANNOTATOR: OK, RESEARCHER: REFUSED}
RESEARCHER_API = {
    ANONYMOUS: FORBIDDEN,  # session authentication comes first: DRF answers 403, not 401
    NO_ROLE: FORBIDDEN,
    ANNOTATOR: FORBIDDEN,
    RESEARCHER: OK,
    ROBOT_TOKEN: FORBIDDEN,
    SUPERUSER: OK,
}
ANNOTATOR_API = {**RESEARCHER_API, ANNOTATOR: OK, RESEARCHER: FORBIDDEN}
ENGINE_API = {
    ANONYMOUS: UNAUTHENTICATED,
    NO_ROLE: FORBIDDEN,
    ANNOTATOR: FORBIDDEN,
    RESEARCHER: OK,
    ROBOT_TOKEN: OK,
    SUPERUSER: OK,
}
STAFF_ADMIN = {
    ANONYMOUS: ADMIN_LOGIN,
    NO_ROLE: ADMIN_LOGIN,
    ANNOTATOR: ADMIN_LOGIN,
    RESEARCHER: OK,
    ROBOT_TOKEN: ADMIN_LOGIN,
    SUPERUSER: OK,
}
# A single token's admin pages would print its key: nobody gets them, superusers included.
TOKEN_ADMIN_OBJECT = {**STAFF_ADMIN, RESEARCHER: FORBIDDEN, SUPERUSER: FORBIDDEN}


@dataclass(frozen=True)
class Rule:
    """How to call a URL and what each role gets."""

    access: dict[str, str]
    method: str = "get"
    ok: tuple[int, ...] = (200,)
    # URL parameter -> key of the samples (parameters not named here use their own name).
    params: dict[str, str] = field(default_factory=dict)
    # The body of a post, from the samples; None for an empty form.
    data: Callable[[dict], dict] | None = None
    # Whether an OK answer may redirect to the login page (logging out does).
    may_lead_to_login: bool = False


# Participant pages are public by design: the participant token in the URL is the credential.
PARTICIPANT_PAGE = Rule(PUBLIC, ok=(200, 302))
# Login redirects a signed-in user home; 302 is the answer a form post gets when it worked.
FORM_POST = (200, 302, 400)
API_ANSWERS = (200, 201, 204, 400, 404)


def empty_json(samples: dict) -> dict:
    """Return an empty JSON object: the APIs take JSON bodies only (a form body gets 415)."""
    return {}


RULES: dict[str, Rule] = {
    # studies
    "home": Rule(SIGNED_IN),
    "login": Rule(PUBLIC, ok=(200, 302)),
    "logout": Rule(PUBLIC, method="post", ok=(302,), may_lead_to_login=True),
    "tokens": Rule(RESEARCHER_PAGE),
    "robot-new": Rule(RESEARCHER_PAGE, method="post", ok=(400,)),  # no name given
    "token-new": Rule(RESEARCHER_PAGE, method="post", params={"user_id": "robot_id"}),
    "token-revoke": Rule(RESEARCHER_PAGE, method="post", ok=(302,), params={"user_id": "robot_id"}),
    "study-page": Rule(RESEARCHER_PAGE),
    "study-people": Rule(RESEARCHER_PAGE),
    # The demo is live: launching it is refused (400), closing and reopening it work (302).
    "study-launch": Rule(RESEARCHER_PAGE, method="post", ok=(302, 400)),
    "study-close": Rule(RESEARCHER_PAGE, method="post", ok=(302, 400)),
    "study-reopen": Rule(RESEARCHER_PAGE, method="post", ok=(302, 400)),
    "study-new": Rule(RESEARCHER_PAGE),
    "study-edit": Rule(RESEARCHER_PAGE),
    "study-duplicate": Rule(RESEARCHER_PAGE),
    "study-bundle-import": Rule(RESEARCHER_PAGE),
    "study-bundle-export": Rule(RESEARCHER_PAGE),
    "import-job": Rule(RESEARCHER_PAGE, params={"pk": "import_job"}),
    "import-job-status": Rule(RESEARCHER_PAGE, params={"pk": "import_job"}),
    "study-markdown-preview": Rule(RESEARCHER_PAGE, method="post"),
    "media": Rule(PUBLIC),
    "study-monologues": Rule(RESEARCHER_PAGE),
    "study-probe-points": Rule(RESEARCHER_PAGE),
    "study-distractors": Rule(RESEARCHER_PAGE),
    "study-monologue": Rule(RESEARCHER_PAGE),
    "study-monologue-waveform": Rule(RESEARCHER_PAGE),
    "study-monologue-boundary": Rule(RESEARCHER_PAGE, method="post", ok=(404,)),  # no word given
    "study-lexicon": Rule(RESEARCHER_PAGE),
    "study-monologue-alignment": Rule(RESEARCHER_PAGE, params={"pk": "monologue_id"}),
    # The demo's monologues have aligned recordings: their timing downloads.
    "study-monologue-timing": Rule(
        RESEARCHER_PAGE, params={"pk": "monologue_id", "kind": "timing_format"}
    ),
    # Opened to everyone by API_DOCS_PUBLIC (tests/test_api_docs.py).
    "schema": Rule(RESEARCHER_PAGE),
    "api-docs": Rule(RESEARCHER_PAGE),
    "study-scene": Rule(RESEARCHER_PAGE),
    "study-objects": Rule(RESEARCHER_PAGE),
    "study-object-add": Rule(RESEARCHER_PAGE, method="post", ok=(400,)),  # no label given
    "study-object-polygon": Rule(
        RESEARCHER_API, method="post", ok=API_ANSWERS, data=empty_json, params={"pk": "object"}
    ),
    # modeling
    "modeling:observe": Rule(
        ENGINE_API, method="post", data=lambda samples: {"run": samples["run"], "utterance": {}}
    ),
    "modeling:study": Rule(RESEARCHER_PAGE),
    "modeling:run_create": Rule(RESEARCHER_PAGE, method="post", ok=FORM_POST),
    # Takes a run's forms into the survey's rating item: a change of the study.
    "modeling:rating_forms": Rule(RESEARCHER_PAGE, method="post", ok=(302,)),
    "modeling:rating_plan": Rule(RESEARCHER_PAGE),
    "modeling:compare": Rule(RESEARCHER_PAGE),
    "modeling:report": Rule(RESEARCHER_PAGE, params={"pk": "run"}),
    "modeling:run_status": Rule(RESEARCHER_PAGE, params={"pk": "run"}),
    "modeling:download": Rule(RESEARCHER_PAGE, params={"pk": "run"}),
    "modeling:figure": Rule(RESEARCHER_PAGE, params={"pk": "run"}),
    "modeling:table": Rule(RESEARCHER_PAGE, params={"pk": "run"}),
    "modeling:evaluation": Rule(RESEARCHER_PAGE, params={"pk": "run"}),
    "modeling:model": Rule(RESEARCHER_PAGE, params={"pk": "run"}),
    "modeling:plan": Rule(RESEARCHER_PAGE),
    "modeling:data_import": Rule(RESEARCHER_PAGE),
    "modeling:data_study_new": Rule(RESEARCHER_PAGE),
    "modeling:plan_detail": Rule(RESEARCHER_PAGE, params={"pk": "plan"}),
    "modeling:plan_status": Rule(RESEARCHER_PAGE, params={"pk": "plan"}),
    "modeling:plan_figure": Rule(RESEARCHER_PAGE, params={"pk": "plan"}),
    "modeling:export_forms": Rule(RESEARCHER_PAGE),
    # annotator pages
    "annotator:progress": Rule(ANNOTATOR_PAGE),
    "annotator:annotate": Rule(ANNOTATOR_PAGE),
    "annotator:agreement": Rule(RESEARCHER_PAGE),
    "annotator:adjudicate": Rule(RESEARCHER_PAGE, method="post", ok=FORM_POST),
    "annotator:accept-majority": Rule(RESEARCHER_PAGE, method="post", ok=FORM_POST),
    "annotator:manage": Rule(RESEARCHER_PAGE),
    "annotator:assignments": Rule(RESEARCHER_PAGE, method="post", ok=FORM_POST),
    "annotator:reopen": Rule(RESEARCHER_PAGE, method="post", ok=(*FORM_POST, 404)),
    "annotator:layers": Rule(RESEARCHER_PAGE, method="post", ok=FORM_POST),
    "annotator:cue-kind-add": Rule(RESEARCHER_PAGE, method="post", ok=FORM_POST),
    "annotator:cue-kind-remove": Rule(RESEARCHER_PAGE, method="post", ok=FORM_POST),
    "annotator:export-annotations": Rule(RESEARCHER_PAGE),
    "annotator:export-linguistic": Rule(RESEARCHER_PAGE),
    "annotator:export-cues": Rule(RESEARCHER_PAGE),
    "annotator:export-cue-intervals": Rule(RESEARCHER_PAGE),
    "annotator:export-agreement": Rule(RESEARCHER_PAGE),
    "annotator:cue-adjudicate": Rule(RESEARCHER_PAGE, method="post", ok=FORM_POST),
    "annotator:cue-imports": Rule(RESEARCHER_PAGE),
    # Nobody has an upload waiting for its mapping in the matrix: every researcher gets 404.
    "annotator:cue-import-map": Rule(RESEARCHER_PAGE, ok=(404,)),
    "annotator:cue-import-remove": Rule(RESEARCHER_PAGE, method="post", ok=(404,)),
    # annotator API
    "annotator:api-mention-create": Rule(
        ANNOTATOR_API, method="post", ok=API_ANSWERS, data=empty_json
    ),
    "annotator:api-mention": Rule(
        ANNOTATOR_API, method="patch", ok=API_ANSWERS, data=empty_json, params={"pk": "mention"}
    ),
    "annotator:api-monologue-mentions": Rule(
        ANNOTATOR_API, ok=API_ANSWERS, params={"pk": "monologue_id"}
    ),
    "annotator:api-monologue-cues": Rule(
        ANNOTATOR_API, ok=API_ANSWERS, params={"pk": "monologue_id"}
    ),
    "annotator:api-cue": Rule(
        ANNOTATOR_API, method="patch", ok=API_ANSWERS, data=empty_json, params={"pk": "cue"}
    ),
    "annotator:api-undo": Rule(
        ANNOTATOR_API, method="post", ok=API_ANSWERS, data=empty_json, params={"pk": "monologue_id"}
    ),
    "annotator:api-redo": Rule(
        ANNOTATOR_API, method="post", ok=API_ANSWERS, data=empty_json, params={"pk": "monologue_id"}
    ),
    "annotator:api-checks": Rule(ANNOTATOR_API, ok=API_ANSWERS, params={"pk": "monologue_id"}),
    "annotator:api-submit": Rule(
        ANNOTATOR_API, method="post", ok=API_ANSWERS, data=empty_json, params={"pk": "monologue_id"}
    ),
    "annotator:api-suggestions": Rule(ANNOTATOR_API, ok=API_ANSWERS, params={"pk": "monologue_id"}),
    "annotator:api-suggestion-reject": Rule(
        ANNOTATOR_API, method="post", ok=API_ANSWERS, data=empty_json
    ),
    "annotator:api-adjudicate": Rule(
        RESEARCHER_API, method="post", ok=API_ANSWERS, data=empty_json
    ),
    "annotator:api-agreement": Rule(RESEARCHER_API),
    # survey: participant pages
    "survey:entry": PARTICIPANT_PAGE,
    "survey:consent": Rule(PUBLIC, method="post", ok=FORM_POST),
    "survey:audio-check": PARTICIPANT_PAGE,
    # The participant's own sound-check word, scene and attention pictures: 403 off their step.
    "survey:audio-check-word": Rule(PUBLIC, ok=(200, 403, 404), params={"name": "audio_name"}),
    "survey:calibration": PARTICIPANT_PAGE,
    "survey:screen": PARTICIPANT_PAGE,
    "survey:screened-out": PARTICIPANT_PAGE,
    # The headphone screening's sounds, through the participation: 403 off their step.
    "survey:calibration-sound": Rule(PUBLIC, ok=(200, 403, 404), params={"name": "audio_name"}),
    "survey:screen-sound": Rule(
        PUBLIC, ok=(200, 403, 404), params={"trial": "trial", "name": "audio_name"}
    ),
    "survey:memorise": PARTICIPANT_PAGE,
    "survey:scene-picture": Rule(PUBLIC, ok=(200, 403)),
    "survey:listen": PARTICIPANT_PAGE,
    # The participant's own recording: 403 once the replay policy or the step is over.
    "survey:listen-audio": Rule(
        PUBLIC, ok=(200, 403, 404), params={"utterance": "utterance", "name": "audio_name"}
    ),
    "survey:question": PARTICIPANT_PAGE,
    "survey:rate": PARTICIPANT_PAGE,
    "survey:attention": PARTICIPANT_PAGE,
    "survey:attention-picture": Rule(PUBLIC, ok=(200, 403, 404), params={"index": "picture"}),
    "survey:demographics": PARTICIPANT_PAGE,
    "survey:finish": PARTICIPANT_PAGE,
    "survey:technical-problem": Rule(PUBLIC, method="post", ok=FORM_POST),
    "survey:problem-end": PARTICIPANT_PAGE,
    "survey:events": Rule(PUBLIC, method="post", ok=(200, 400, 404, 409)),
    # The participant's withdrawal link: its signature is the credential; GET only confirms.
    "survey:withdraw": Rule(PUBLIC, ok=(200, 404, 410)),
    # survey: researcher pages
    "survey:dashboard": Rule(RESEARCHER_PAGE),
    "survey:settings": Rule(RESEARCHER_PAGE),
    "survey:rating": Rule(RESEARCHER_PAGE),
    "survey:rating-continuation": Rule(RESEARCHER_PAGE, method="post", ok=FORM_POST),
    "survey:rating-every-cell": Rule(RESEARCHER_PAGE, method="post", ok=FORM_POST),
    "survey:test-run": Rule(RESEARCHER_PAGE, ok=(302,)),  # starts a flagged participation
    "survey:export": Rule(RESEARCHER_PAGE),
    "survey:data-rights": Rule(RESEARCHER_PAGE),
    "survey:participant-export": Rule(RESEARCHER_PAGE, method="post", ok=(400,)),  # no id given
    "survey:erase": Rule(RESEARCHER_PAGE, method="post", ok=(400,)),  # no id given
    "survey:audit": Rule(RESEARCHER_PAGE),
    "survey:prolific": Rule(RESEARCHER_PAGE),
    # An empty token is refused with a message on the settings page it redirects to.
    "survey:prolific-token": Rule(RESEARCHER_PAGE, method="post", ok=(302,)),
    "survey:prolific-setup": Rule(RESEARCHER_PAGE, method="post", ok=(400,)),  # nothing given
    # The demo has no token: the work is refused with a message on the page it redirects to.
    "survey:prolific-work": Rule(
        RESEARCHER_PAGE, method="post", ok=(302,), params={"kind": "prolific_kind"}
    ),
    # The token admin, explicitly: its list (without keys) for staff, no page of one token.
    "admin:authtoken_tokenproxy_changelist": Rule(STAFF_ADMIN),
    "admin:authtoken_tokenproxy_add": Rule(TOKEN_ADMIN_OBJECT),
    "admin:authtoken_tokenproxy_change": Rule(
        TOKEN_ADMIN_OBJECT, params={"object_id": "robot_with_key"}
    ),
    "admin:authtoken_tokenproxy_delete": Rule(
        TOKEN_ADMIN_OBJECT, params={"object_id": "robot_with_key"}
    ),
    "admin:authtoken_tokenproxy_history": Rule(
        TOKEN_ADMIN_OBJECT, params={"object_id": "robot_with_key"}
    ),
}
# What each URL naming a study (or an import) does with it; every URL the researcher opens and
# that names a study must be here, so that no study's page is open to every researcher.
STUDY_USE: dict[str, str] = {
    **dict.fromkeys(
        [
            "study-page",
            "study-edit",
            "study-duplicate",
            "study-bundle-export",
            "study-monologues",
            "study-probe-points",
            "study-distractors",
            "study-lexicon",
            "study-monologue-timing",
            "study-monologue-alignment",
            "study-monologue",
            "study-monologue-waveform",
            "study-scene",
            "study-objects",
            "study-people",
            "modeling:observe",
            "modeling:study",
            # Starting a model run is analysis, which analysts may do.
            "modeling:run_create",
            "modeling:compare",
            "modeling:report",
            "modeling:run_status",
            "modeling:download",
            "modeling:figure",
            "modeling:table",
            "modeling:evaluation",
            "modeling:model",
            "modeling:plan",
            "modeling:data_import",
            "modeling:plan_detail",
            "modeling:plan_status",
            "modeling:plan_figure",
            "modeling:export_forms",
            "modeling:rating_plan",
            "annotator:agreement",
            "annotator:manage",
            "annotator:export-annotations",
            "annotator:export-linguistic",
            "annotator:export-cues",
            "annotator:export-cue-intervals",
            "annotator:export-agreement",
            "annotator:api-agreement",
            "annotator:cue-imports",
            "annotator:cue-import-map",
            "survey:dashboard",
            "survey:settings",
            "survey:rating",
            "survey:export",
            "survey:data-rights",
            "survey:participant-export",  # a read an analyst may make
            "survey:audit",
            "survey:prolific",
        ],
        READ,
    ),
    **dict.fromkeys(
        [
            "study-launch",
            "study-close",
            "study-reopen",
            "study-object-add",
            "study-object-polygon",
            "study-monologue-boundary",
            "annotator:adjudicate",
            "annotator:accept-majority",
            "annotator:assignments",
            "annotator:reopen",
            "annotator:layers",
            "annotator:cue-kind-add",
            "annotator:cue-kind-remove",
            "annotator:api-adjudicate",
            "annotator:cue-adjudicate",
            "annotator:cue-import-remove",
            "survey:test-run",  # starts a participation
            "survey:rating-continuation",
            "survey:rating-every-cell",
            "modeling:rating_forms",
            "survey:erase",
            "survey:prolific-token",
            "survey:prolific-setup",
            "survey:prolific-work",
        ],
        WRITE,
    ),
    **dict.fromkeys(["import-job", "import-job-status"], OWN),
}


def expected_answer(name: str, rule: Rule, role: str) -> str:
    """Return the class of answer role gets from the URL name under its rule."""
    researchers = rule.access[RESEARCHER]
    if role not in (ANALYST, OTHERS_STUDY):
        return rule.access[role]
    use = STUDY_USE.get(name)
    if researchers != OK or use is None:
        return researchers
    if role == OTHERS_STUDY or use == OWN:
        return NOT_FOUND
    if use == WRITE:
        return FORBIDDEN if rule.access is RESEARCHER_API else REFUSED
    return OK


# Every other admin URL: staff only (researchers are staff), the admin's own log-in for the rest;
# requested for the index and each model's list. Researchers hold no permission on auth's models.
ADMIN_NAMESPACE = "admin"
ADMIN_RULE = Rule(STAFF_ADMIN, ok=(200, 403))


def url_patterns(urlconf=None) -> list[tuple[str | None, str | None, URLPattern]]:
    """Return every URL pattern of the resolver with its namespaced name and its namespace."""

    def walk(patterns, namespace):
        for pattern in patterns:
            if isinstance(pattern, URLResolver):
                inner = pattern.namespace
                yield from walk(
                    pattern.url_patterns,
                    f"{namespace}:{inner}" if namespace and inner else inner or namespace,
                )
            elif isinstance(pattern, URLPattern):
                name = pattern.name and (
                    f"{namespace}:{pattern.name}" if namespace else pattern.name
                )
                yield name, namespace, pattern

    return list(walk(get_resolver(urlconf).url_patterns, None))


def urls_without_a_rule(urlconf=None) -> list[str]:
    """Return the name (or route, if unnamed) of every URL outside the admin without a rule."""
    return [
        name or str(pattern.pattern)
        for name, namespace, pattern in url_patterns(urlconf)
        if namespace != ADMIN_NAMESPACE and name not in RULES
    ]


def test_every_url_of_a_study_says_what_it_does_with_it():
    of_a_study = {
        name
        for name, _, pattern in url_patterns()
        if name in RULES
        and RULES[name].access[RESEARCHER] == OK
        and RULES[name].access[ANONYMOUS] != OK  # participant pages: their token decides
        and {"slug", "pk", "run"} & set(pattern.pattern.regex.groupindex)
    }
    assert not of_a_study - set(STUDY_USE), (
        f"{sorted(of_a_study - set(STUDY_USE))} name a study or an import: add each to "
        "STUDY_USE in tests/test_access.py (READ, WRITE or OWN)."
    )


def test_every_url_has_an_access_rule():
    missing = urls_without_a_rule()
    assert not missing, (
        f"No access rule for {missing}: add each URL's name to RULES in tests/test_access.py "
        "with its access profile (who may open it), or name the URL first."
    )
    known = {name for name, _, _ in url_patterns()}
    assert not set(RULES) - known, f"RULES names URLs that no longer exist: {set(RULES) - known}"


def test_a_new_url_without_a_rule_is_found():
    def page(request):
        raise AssertionError("never called")

    urlconf = ModuleType("urls_with_two_more")
    urlconf.urlpatterns = [
        *get_resolver().url_patterns,
        path("lockout/", page, name="lockout"),
        path("unnamed/", page),
    ]
    assert urls_without_a_rule(urlconf) == ["lockout", "unnamed/"]


@pytest.fixture
def matrix_world(seeded_demo):
    """Return the demo study with one account per role and a sample for every URL parameter."""
    study = seeded_demo
    annotator = User.objects.get(username="annotator1")  # a demo annotator with mentions
    mention = Mention.objects.filter(annotator=annotator).select_related("utterance").first()
    monologue = mention.utterance.monologue
    run = ModelRun.objects.filter(study=study, status=ModelRun.Status.FINISHED).first()
    robot, robot_key = robot_create(name="matrix-robot")
    target, _ = robot_create(name="matrix-target")  # the robot whose key the token pages change
    participant = Participant.objects.filter(study=study).first()
    samples = {
        "slug": study.slug,
        "monologue": monologue.slug,
        "monologue_id": monologue.pk,
        "mention": mention.pk,
        "run": run.pk,
        "pk": run.pk,
        "plan": StudyPlan.objects.get(study=study).pk,  # the demo's plan from its run
        # As the participant's pages sign it (the signature is the participant's credential).
        "token": resolve(step_url(participant)).kwargs["token"],
        "signed": withdrawal_sign(participant),
        "which": "q1",
        "kind": "participants",
        "prolific_kind": "review",
        "name": "accuracy",
        "fmt": "svg",
        "timing_format": "textgrid",
        "robot_id": target.pk,
        "robot_with_key": robot.pk,  # whose token nothing in the matrix changes
        "path": study.scene.image.name,
        "object": study.scene_objects.first().pk,
        "utterance": monologue.utterances.first().pk,
        "audio_name": "0.ogg",
        "picture": 0,
        "trial": 1,
    }
    users = {
        NO_ROLE: UserFactory(),
        ANNOTATOR: annotator,
        RESEARCHER: ResearcherFactory(),
        SUPERUSER: UserFactory(is_superuser=True, is_staff=True),
        ANALYST: ResearcherFactory(),
        OTHERS_STUDY: ResearcherFactory(),
    }
    # seed_demo made the demo researcher the owner.
    membership_add(study=study, username=users[RESEARCHER].username, role=COLLABORATOR)
    membership_add(study=study, username=users[ANALYST].username, role=ANALYST_ROLE)
    # A cue of the demo annotator, who marks none in the demo.
    source = CueSource.objects.create(monologue=monologue, annotator=annotator)
    samples["cue"] = Cue.objects.create(
        source=source,
        kind=cue_kinds_ensure(study=study)[0],
        scene_object=study.scene_objects.first(),
        start_seconds=0.0,
        end_seconds=0.5,
    ).pk
    samples["import_job"] = ImportJob.objects.create(
        kind=ImportJob.Kind.BUNDLE,
        status=ImportJob.Status.FAILED,
        problems=["a problem"],
        created_by=users[RESEARCHER],
    ).pk
    return {"samples": samples, "users": users, "robot_key": robot_key, "run": run}


def client_for(role: str, world: dict) -> Client:
    if role == ROBOT_TOKEN:
        return Client(HTTP_AUTHORIZATION=f"Token {world['robot_key']}")
    client = Client()
    if role in world["users"]:
        client.force_login(world["users"][role])
    return client


def requests_to_make(world: dict) -> list[tuple[str, str, Rule]]:
    """Return (name, URL, rule) of every URL to request: all but the admin's, and admin lists."""
    samples = world["samples"]
    made = []
    for name, namespace, pattern in url_patterns():
        if name in RULES:
            rule = RULES[name]
        elif namespace == ADMIN_NAMESPACE and name and name.endswith(("_changelist", ":index")):
            rule = ADMIN_RULE
        else:
            continue
        keys = pattern.pattern.regex.groupindex
        kwargs = {key: samples[rule.params.get(key, key)] for key in keys}
        made.append((name, reverse(name, kwargs=kwargs), rule))
    return made


def answer_class(response, rule: Rule) -> str:
    """Return the class of answer response belongs to, or a description of what it is."""
    status = response.status_code
    location = response.get("Location", "")
    if status in rule.ok and status != 302:
        return OK
    if status == 302 and location.startswith(reverse("admin:login")):
        return ADMIN_LOGIN
    if status == 302 and location.startswith(reverse("login")) and not rule.may_lead_to_login:
        return LOGIN
    if status == 401:
        return UNAUTHENTICATED
    if status == 403:
        page = response.content.decode()
        if "This page is not open to your account" in page and "is for <strong>" in page:
            return REFUSED
        return FORBIDDEN
    if status in rule.ok:
        return OK
    return f"status {status} {location}".strip()


def test_every_url_answers_each_role_as_its_rule_says(matrix_world):
    world = matrix_world
    wrong = []
    for role in ROLES:
        for name, url, rule in requests_to_make(world):
            client = client_for(role, world)
            call = getattr(client, rule.method)
            response = (
                call(url, rule.data(world["samples"]), content_type="application/json")
                if rule.data is not None
                else call(url)
            )
            expected = expected_answer(name, rule, role)
            got = (
                NOT_FOUND
                if expected == NOT_FOUND and response.status_code == 404
                else answer_class(response, rule)
            )
            if got != expected:
                wrong.append(f"{role} {rule.method.upper()} {url} ({name}): {got}, not {expected}")
            if got == REFUSED:
                page = response.content.decode()
                user = world["users"][role]
                assert f"signed in as <strong>{user.username}</strong>" in page, url
                assert 'href="/"' in page and "Log out" in page, url
    assert not wrong, "\n".join(wrong)


# Item 7: a signed-in user without the role gets a 403 page, never a redirect loop.


@pytest.mark.parametrize(
    ("make_user", "url_name", "needed", "held"),
    [
        (AnnotatorFactory, "survey:dashboard", "a researcher", "an annotator"),
        (ResearcherFactory, "annotator:progress", "an annotator", "a researcher"),
        (UserFactory, "modeling:study", "a researcher", "an account without a role"),
    ],
    ids=["annotator-on-researcher-page", "researcher-on-annotator-page", "role-less"],
)
def test_a_signed_in_user_without_the_role_gets_a_page_saying_why(
    client, demo_study, make_user, url_name, needed, held
):
    user = make_user()
    client.force_login(user)
    response = client.get(reverse(url_name, args=[demo_study.slug]), follow=True)
    assert response.redirect_chain == []  # no detour through the login page and back
    assert response.status_code == 403
    page = response.content.decode()
    assert f"You are signed in as <strong>{user.username}</strong>, {held}." in page
    assert f"The page you asked for is for <strong>{needed}</strong>." in page
    assert '<a href="/">Back to the home page</a>' in page
    assert 'action="/accounts/logout/"' in page


def test_anonymous_users_are_still_sent_to_log_in_and_come_back(client, demo_study):
    url = reverse("survey:dashboard", args=[demo_study.slug])
    response = client.get(url)
    assert response.status_code == 302
    assert response["Location"] == f"{reverse('login')}?next={url}"


# Item 6: the engine's observe step, for researchers and robot accounts only.


def observe(client: Client, run: ModelRun):
    return client.post(
        reverse("modeling:observe"),
        {"run": run.pk, "utterance": {}},
        content_type="application/json",
    )


@pytest.fixture
def finished_demo_run(seeded_demo):
    return ModelRun.objects.filter(study=seeded_demo, status=ModelRun.Status.FINISHED).first()


@pytest.mark.parametrize(
    ("make_user", "status"),
    [(UserFactory, 403), (AnnotatorFactory, 403), (ResearcherFactory, 200)],
    ids=["no-role", "annotator", "researcher"],
)
@pytest.mark.parametrize("credential", ["session", "token"])
def test_observe_takes_researchers_only_among_people(
    finished_demo_run, make_user, status, credential
):
    user = make_user()
    if status == 200:  # a researcher observes with their own studies' runs (see the next test)
        membership_add(study=finished_demo_run.study, username=user.username, role=ANALYST_ROLE)
    if credential == "token":
        client = Client(HTTP_AUTHORIZATION=f"Token {Token.objects.create(user=user).key}")
    else:
        client = Client()
        client.force_login(user)
    response = observe(client, finished_demo_run)
    assert response.status_code == status, response.content
    if status == 403:
        assert response.json() == {
            "detail": "Only researchers and robot accounts may call the engine."
        }
    else:
        # The demo study has referring forms: its run's tree chooses a form too.
        assert set(response.json()) == {
            "run", "beliefs", "status", "referring_form", "form", "steps_since_mention",
        }  # fmt: skip


@pytest.mark.parametrize("credential", ["session", "token"])
def test_observe_answers_another_researchers_run_as_no_run(finished_demo_run, credential):
    user = ResearcherFactory()
    if credential == "token":
        client = Client(HTTP_AUTHORIZATION=f"Token {Token.objects.create(user=user).key}")
    else:
        client = Client()
        client.force_login(user)
    response = observe(client, finished_demo_run)
    assert response.status_code == 404
    assert response.json() == {"detail": f"No finished model run {finished_demo_run.pk}."}


def test_observe_takes_a_robot_accounts_token_and_refuses_anonymous_calls(finished_demo_run):
    _, key = robot_create(name="tube-robot")
    response = observe(Client(HTTP_AUTHORIZATION=f"Token {key}"), finished_demo_run)
    assert response.status_code == 200, response.content
    anonymous = observe(Client(), finished_demo_run)
    assert anonymous.status_code == 401
    assert anonymous.json() == {"detail": "Authentication credentials were not provided."}


def test_a_robot_token_opens_nothing_but_observe(finished_demo_run, seeded_demo):
    _, key = robot_create(name="tube-robot")
    client = Client(HTTP_AUTHORIZATION=f"Token {key}")
    agreement = client.get(reverse("annotator:api-agreement", args=[seeded_demo.slug]))
    assert agreement.status_code == 403
    assert agreement.json() == {"detail": "Only researchers can do this."}
    assert client.get(reverse("tokens")).status_code == 302  # a page: the token means nothing


def test_a_robot_account_has_no_password_and_the_robot_role_only():
    robot, _ = robot_create(name="tube-robot")
    assert not robot.has_usable_password()
    assert list(robot.groups.values_list("name", flat=True)) == [ROBOT]
    assert not robot.is_staff and not robot.is_superuser
    assert Group.objects.filter(name=ROBOT).exists()  # made by a migration, not by the service
