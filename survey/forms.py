"""Parsing of participants' URL parameters and posts, and of the researcher's settings."""

import re
from collections.abc import Mapping
from typing import Any

from django import forms
from django.core.exceptions import ValidationError
from django.core.validators import URLValidator

from core.bodies import BodyError, decode_json
from studies.models import Study
from survey.audio import AUDIO_CHECK_WORDS
from survey.entry import Entry
from survey.errors import EntryError, StepError
from survey.models import MAX_SCREEN_TRIALS, Participant, RatingSource, SurveyItems, SurveySettings
from survey.services.events import MAX_EVENTS_BODY_BYTES
from survey.signatures import test_run_check

MTURK_PREVIEW = "ASSIGNMENT_ID_NOT_AVAILABLE"
PLATFORM_ID_RE = re.compile(r"^[A-Za-z0-9_.:-]{1,100}$")


def _platform_id(query: Mapping[str, str], name: str, *, required: bool = True) -> str:
    value = (query.get(name) or "").strip()
    if not value:
        if required:
            raise EntryError(f"The link lacks the parameter {name}.")
        return ""
    if not PLATFORM_ID_RE.match(value):
        raise EntryError(f"The parameter {name} is not a valid identifier.")
    return value


def _submit_address(query: Mapping[str, str]) -> str:
    """Return MTurk's turkSubmitTo parameter (an https address), or raise EntryError."""
    value = (query.get("turkSubmitTo") or "").strip()
    if not value:
        return ""
    limit = Participant._meta.get_field("turk_submit_to").max_length
    # The URL validator lets control characters (a NUL byte) through in the path.
    valid = len(value) <= limit and value.isprintable()
    try:
        URLValidator(schemes=["https"])(value)
    except ValidationError:
        valid = False
    if not valid:
        raise EntryError("The parameter turkSubmitTo is not a valid address.")
    return value


def is_mturk_preview(query: Mapping[str, str]) -> bool:
    """Return whether the query is an MTurk HIT preview (no assignment accepted yet)."""
    return query.get("assignmentId") == MTURK_PREVIEW


def entry_from_query(query: Mapping[str, str], *, study: Study) -> Entry:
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
            turk_submit_to=_submit_address(query),
        )
    if "test" in query:
        test_run_check(query["test"], study=study)
        return Entry(platform=Participant.Platform.DIRECT, is_test=True)
    return Entry(platform=Participant.Platform.DIRECT)


class StepForm(forms.Form):
    """A participant's post; a post the form cannot read is refused with ``refusal``."""

    refusal = "The answer could not be read."

    @classmethod
    def posted(cls, data: Mapping[str, Any]) -> dict[str, Any]:
        """Return the cleaned fields of a post, or raise StepError with the form's refusal."""
        form = cls(data)
        if not form.is_valid():
            raise StepError(cls.refusal)
        return form.cleaned_data


class ConsentForm(StepForm):
    refusal = "Choose whether you agree to take part."

    entry = forms.CharField()
    decision = forms.ChoiceField(choices=[("agree", "I agree"), ("decline", "I do not agree")])


class AudioCheckForm(StepForm):
    refusal = "Choose one of the four words."

    word = forms.ChoiceField(choices=[(w, w) for w in AUDIO_CHECK_WORDS])


class ScreenAnswerForm(StepForm):
    """One answer of a headphone test: the trial it answers and the sound chosen (1-3)."""

    refusal = "Choose the first, second or third sound."

    trial = forms.IntegerField(min_value=1)
    answer = forms.TypedChoiceField(choices=[(n, n) for n in (1, 2, 3)], coerce=int)


class ObjectSlugsField(forms.MultipleChoiceField):
    """A list of object slugs; the service checks them against the study's objects."""

    def valid_value(self, value: str) -> bool:
        return True


class AnswerForm(StepForm):
    object = ObjectSlugsField(required=False)
    none = forms.BooleanField(required=False)


class RatingForm(StepForm):
    refusal = "Choose a rating from 1 to 7."

    # The service checks the range, so that a form and a direct call say the same.
    value = forms.IntegerField(error_messages={"required": "Choose a rating from 1 to 7."})


class AttentionForm(StepForm):
    refusal = "Choose one of the pictures."

    choice = forms.IntegerField(
        min_value=0, error_messages={"required": "Choose one of the pictures."}
    )


class TechnicalProblemForm(StepForm):
    """The listen page's way out: the utterance that failed and the page's clock."""

    refusal = "The report could not be read."

    utterance = forms.IntegerField(min_value=1, required=False)
    t = forms.FloatField(min_value=0, max_value=24 * 3600 * 1000, required=False)


def events_posted(raw: bytes) -> Any:
    """Return the events of a post's JSON body {"events": [...]}, or raise BodyError."""
    payload = decode_json(raw, max_bytes=MAX_EVENTS_BODY_BYTES)
    if not isinstance(payload, dict) or set(payload) != {"events"}:
        raise BodyError('The body must be {"events": [...]}.')
    return payload["events"]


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


# Ten years: longer than any ethics board keeps an id it can pseudonymise.
MAX_RETENTION_DAYS = 3650
PROLIFIC_CODE_RE = re.compile(r"^[A-Za-z0-9_-]+\Z")
PROLIFIC_CODE_FIELDS = (
    "prolific_code_valid",
    "prolific_code_excluded",
    "prolific_code_technical",
    "prolific_code_screened_out",
)


SCREEN_FIELDS = ("headphone_screen", "screen_trials", "screen_pass_mark", "screen_fail")


class RatingSetupForm(forms.Form):
    """What participants answer and which form sources the rating compares."""

    items = forms.ChoiceField(
        choices=SurveyItems.choices, label="Participants answer", widget=forms.RadioSelect
    )
    sources = forms.MultipleChoiceField(
        choices=RatingSource.choices,
        required=False,
        label="Form sources to compare",
        widget=forms.CheckboxSelectMultiple,
        help_text="Each participant rates one of them per cell, in balanced numbers.",
    )


class ContinuationForm(forms.Form):
    """One cell's continuation as the rating page posts it; the service checks the rest."""

    monologue = forms.CharField(max_length=50)
    prefix = forms.IntegerField(label="Prefix")
    target = forms.CharField(max_length=50, label="Object")
    noun = forms.CharField(max_length=200, label="Its name", required=False)
    template = forms.CharField(max_length=1000, label="Continuation", required=False)


class ContinuationsFillForm(forms.Form):
    """One continuation for every cell, as the rating page posts it."""

    target = forms.CharField(max_length=50, label="Object")
    noun = forms.CharField(max_length=200, label="Its name", required=False)
    template = forms.CharField(max_length=1000, label="Continuation", required=False)
    replace = forms.BooleanField(required=False, label="Replace the cells' own continuations")


class SurveySettingsForm(forms.ModelForm):
    """The survey settings of a study, as the researcher edits them on its settings page."""

    class Meta:
        model = SurveySettings
        fields = [
            "target_per_cell",
            "reservation_minutes",
            "exclusion_group",
            "memorise_seconds",
            "replay_policy",
            "audio_check",
            "headphone_screen",
            "screen_trials",
            "screen_pass_mark",
            "screen_fail",
            "none_option",
            "counterbalance_order",
            "prolific_completion_url",
            "prolific_code_valid",
            "prolific_code_excluded",
            "prolific_code_technical",
            "prolific_code_screened_out",
            "mturk_mode",
            "pseudonymise_after_days",
        ]
        labels = {
            "pseudonymise_after_days": "Pseudonymise platform ids after (days)",
            "prolific_completion_url": "Prolific completion URL",
            "prolific_code_valid": "Prolific code: completed",
            "prolific_code_excluded": "Prolific code: failed the attention check",
            "prolific_code_technical": "Prolific code: technical problem",
            "prolific_code_screened_out": "Prolific code: screened out (headphone test)",
            "screen_trials": "Trials per headphone test",
            "screen_pass_mark": "Pass mark (correct answers)",
            "screen_fail": "A participant who fails",
            "mturk_mode": "MTurk mode",
        }
        help_texts = {
            "prolific_completion_url": "Participants are sent here with ?cc=CODE when they finish. "
            "Leave it empty if the study does not recruit on Prolific.",
            "prolific_code_valid": "From the study's page on Prolific. Without it, Prolific "
            "participants are refused.",
        }

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # The admin's reading of a bare host: https, the only scheme Prolific's pages use.
        self.fields["prolific_completion_url"] = forms.URLField(
            assume_scheme="https",
            max_length=SurveySettings._meta.get_field("prolific_completion_url").max_length,
            label=self.Meta.labels["prolific_completion_url"],
            help_text=self.Meta.help_texts["prolific_completion_url"],
            required=False,
        )
        self.fields["memorise_seconds"].widget.attrs["max"] = 600
        self.fields["pseudonymise_after_days"].widget.attrs.update(min=1, max=MAX_RETENTION_DAYS)
        self.fields["screen_trials"].widget.attrs.update(min=1, max=MAX_SCREEN_TRIALS)
        self.fields["screen_pass_mark"].widget.attrs["min"] = 1
        # A post that leaves the screening out (an older form, a script) keeps it as it was.
        for name in SCREEN_FIELDS:
            self.fields[name].required = False

    def clean_pseudonymise_after_days(self) -> int | None:
        value = self.cleaned_data["pseudonymise_after_days"]
        if value is not None and not 1 <= value <= MAX_RETENTION_DAYS:
            raise ValidationError(
                f"Keep platform ids between 1 and {MAX_RETENTION_DAYS} days, or leave it empty."
            )
        return value

    def _clean_fields(self):
        super()._clean_fields()
        for name in SCREEN_FIELDS:
            if self.cleaned_data.get(name) in (None, "") and not self.has_error(name):
                self.cleaned_data[name] = getattr(self.instance, name)

    def clean_prolific_completion_url(self) -> str:
        value = self.cleaned_data["prolific_completion_url"]
        # Empty turns the Prolific entry off.
        if value and not value.startswith("https://"):
            raise ValidationError("The completion URL must start with https://.")
        return value

    def clean_memorise_seconds(self) -> int:
        value = self.cleaned_data["memorise_seconds"]
        if value > 600:
            raise ValidationError("Show the scene for at most 600 seconds.")
        return value

    def clean(self):
        cleaned = super().clean()
        seen: dict[str, str] = {}
        for name in PROLIFIC_CODE_FIELDS:
            code = (cleaned.get(name) or "").strip()
            cleaned[name] = code
            if not code:
                continue
            if not PROLIFIC_CODE_RE.match(code):
                self.add_error(name, "A Prolific code holds only letters, digits, '-' and '_'.")
            elif code in seen:
                self.add_error(
                    name,
                    f"The same code as '{self.fields[seen[code]].label}': Prolific could not "
                    "tell these participants apart.",
                )
            else:
                seen[code] = name
        trials, mark = cleaned.get("screen_trials"), cleaned.get("screen_pass_mark")
        if trials is not None and not 1 <= trials <= MAX_SCREEN_TRIALS:
            self.add_error(
                "screen_trials", f"A headphone test has 1 to {MAX_SCREEN_TRIALS} trials."
            )
        elif trials is not None and mark is not None and not 1 <= mark <= trials:
            self.add_error("screen_pass_mark", f"The pass mark must be between 1 and {trials}.")
        if any(cleaned.get(name) for name in PROLIFIC_CODE_FIELDS[1:]) and not (
            cleaned.get("prolific_code_valid")
        ):
            self.add_error("prolific_code_valid", "Set the completion code before the others.")
        return cleaned


class PlatformIdForm(forms.Form):
    """The Prolific PID or MTurk workerId of a participant whose data is asked for or erased."""

    platform_id = forms.CharField(
        label="Prolific or MTurk id",
        max_length=Participant._meta.get_field("worker_id").max_length,
        error_messages={
            "required": "Enter the participant's Prolific or MTurk id.",
            "max_length": "A platform id has at most %(limit_value)d characters.",
        },
    )
    confirm = forms.BooleanField(required=False)
