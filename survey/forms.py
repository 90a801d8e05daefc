"""Parsing of participants' URL parameters and posted answers."""

import re
from collections.abc import Mapping
from dataclasses import asdict

from django import forms
from django.core import signing

from survey.models import Participant
from survey.services import AUDIO_CHECK_WORDS, Entry

MTURK_PREVIEW = "ASSIGNMENT_ID_NOT_AVAILABLE"
PLATFORM_ID_RE = re.compile(r"^[A-Za-z0-9_.:-]{1,100}$")
ENTRY_SALT = "survey.entry"
TEST_RUN_SALT = "survey.test-run"
TOKEN_SALT = "survey.participant"


class EntryError(ValueError):
    """A participant link whose parameters are incomplete or malformed."""


def _platform_id(query: Mapping[str, str], name: str, *, required: bool = True) -> str:
    value = (query.get(name) or "").strip()
    if not value:
        if required:
            raise EntryError(f"The link lacks the parameter {name}.")
        return ""
    if not PLATFORM_ID_RE.match(value):
        raise EntryError(f"The parameter {name} is not a valid identifier.")
    return value


def is_mturk_preview(query: Mapping[str, str]) -> bool:
    """Return whether the query is an MTurk HIT preview (no assignment accepted yet)."""
    return query.get("assignmentId") == MTURK_PREVIEW


def entry_from_query(query: Mapping[str, str], *, study_pk: int) -> Entry:
    """Return the platform entry the query's parameters describe, or raise EntryError."""
    if "PROLIFIC_PID" in query:
        return Entry(
            platform=Participant.Platform.PROLIFIC,
            worker_id=_platform_id(query, "PROLIFIC_PID"),
            platform_study_id=_platform_id(query, "STUDY_ID", required=False),
            platform_session_id=_platform_id(query, "SESSION_ID", required=False),
        )
    if "workerId" in query or "assignmentId" in query:
        return Entry(
            platform=Participant.Platform.MTURK,
            worker_id=_platform_id(query, "workerId"),
            assignment_id=_platform_id(query, "assignmentId"),
            hit_id=_platform_id(query, "hitId"),
            turk_submit_to=(query.get("turkSubmitTo") or "")[:300],
        )
    if "test" in query:
        try:
            signed_pk = signing.loads(query["test"], salt=TEST_RUN_SALT, max_age=24 * 3600)
        except signing.BadSignature as error:
            raise EntryError("This test-run link is not valid (or older than a day).") from error
        if signed_pk != study_pk:
            raise EntryError("This test-run link belongs to another study.")
        return Entry(platform=Participant.Platform.DIRECT, is_test=True)
    return Entry(platform=Participant.Platform.DIRECT)


def test_run_value(study_pk: int) -> str:
    """Return the signed query value that marks a researcher's test run of a study."""
    return signing.dumps(study_pk, salt=TEST_RUN_SALT)


def entry_sign(entry: Entry, token: str) -> str:
    """Return the entry and the new participant's token signed for the consent form."""
    return signing.dumps({"entry": asdict(entry), "token": token}, salt=ENTRY_SALT)


def entry_unsign(value: str) -> tuple[Entry, str]:
    """Return the entry and token of a signed consent form value, or raise EntryError."""
    try:
        data = signing.loads(value, salt=ENTRY_SALT, max_age=24 * 3600)
        return Entry(**data["entry"]), str(data["token"])
    except (signing.BadSignature, KeyError, TypeError) as error:
        raise EntryError(
            "The consent form has expired; please open the study link again."
        ) from error


def token_sign(token: str) -> str:
    """Return the participant token as it appears in URLs and the cookie."""
    return signing.Signer(salt=TOKEN_SALT).sign(token)


def token_unsign(value: str) -> str | None:
    """Return the participant token of a signed value, or None if it was tampered with."""
    try:
        return signing.Signer(salt=TOKEN_SALT).unsign(value)
    except signing.BadSignature:
        return None


class ConsentForm(forms.Form):
    entry = forms.CharField()
    decision = forms.ChoiceField(choices=[("agree", "I agree"), ("decline", "I do not agree")])


class AudioCheckForm(forms.Form):
    word = forms.ChoiceField(choices=[(w, w) for w in AUDIO_CHECK_WORDS])


class ObjectSlugsField(forms.MultipleChoiceField):
    """A list of object slugs; the service checks them against the study's objects."""

    def valid_value(self, value: str) -> bool:
        return True


class AnswerForm(forms.Form):
    object = ObjectSlugsField(required=False)
    none = forms.BooleanField(required=False)


class AttentionForm(forms.Form):
    choice = forms.IntegerField(
        min_value=0, error_messages={"required": "Choose one of the pictures."}
    )


class TechnicalProblemForm(forms.Form):
    """The listen page's way out: the utterance that failed and the page's clock."""

    utterance = forms.IntegerField(min_value=1, required=False)
    t = forms.FloatField(min_value=0, max_value=24 * 3600 * 1000, required=False)


class DemographicsForm(forms.Form):
    age = forms.IntegerField(
        min_value=18,
        max_value=100,
        error_messages={
            "min_value": "Age must be between 18 and 100.",
            "max_value": "Age must be between 18 and 100.",
            "required": "Enter your age.",
            "invalid": "Enter your age as a whole number.",
        },
    )
    gender = forms.ChoiceField(
        choices=Participant.Gender.choices,
        widget=forms.RadioSelect,
        error_messages={"required": "Choose one of the gender options."},
    )
    native_language = forms.CharField(
        max_length=100, error_messages={"required": "Enter your native language."}
    )
