"""Factories and helpers for the survey tests: settings, and participants walked through steps."""

import re
from datetime import timedelta

import factory
from django.test import Client
from django.urls import reverse

from survey.models import ExclusionGroup, Participant, State, SurveySettings
from survey.signatures import token_sign, token_unsign


class ExclusionGroupFactory(factory.django.DjangoModelFactory):
    class Meta:
        model = ExclusionGroup

    name = factory.Sequence(lambda n: f"group-{n}")


class SurveySettingsFactory(factory.django.DjangoModelFactory):
    class Meta:
        model = SurveySettings
        django_get_or_create = ("study",)

    memorise_seconds = 15


PROLIFIC_CODES = {
    "prolific_code_valid": "C0VALID",
    "prolific_code_excluded": "C0EXCL",
    "prolific_code_technical": "C0TECH",
}


def prolific_codes(study, **codes: str) -> SurveySettings:
    """Give the study Prolific completion codes (Prolific entries are refused without them)."""
    settings = SurveySettingsFactory(study=study)
    SurveySettings.objects.filter(pk=settings.pk).update(**{**PROLIFIC_CODES, **codes})
    settings.refresh_from_db()
    # A study object that has read its settings before keeps them cached: read them afresh.
    study.refresh_from_db()
    return settings


def backdate(participant: Participant, seconds: float = 3600) -> None:
    """Pretend the participant entered the current step seconds ago."""
    participant.refresh_from_db()
    Participant.objects.filter(pk=participant.pk).update(
        step_started_at=participant.step_started_at - timedelta(seconds=seconds)
    )
    participant.refresh_from_db()


ENTRY_RE = re.compile(r'name="entry" value="([^"]+)"')


class Walker:
    """Drive one participant through the survey pages with Django's test client."""

    def __init__(self, study, client: Client | None = None):
        self.study = study
        self.client = client or Client()
        self.participant: Participant | None = None

    def entry_page(self, query: str = ""):
        return self.client.get(reverse("survey:entry", args=[self.study.slug]) + query)

    def signed_entry(self, query: str = "") -> str:
        response = self.entry_page(query)
        assert response.status_code == 200, response.content
        match = ENTRY_RE.search(response.content.decode())
        assert match, response.content.decode()[:2000]
        return match.group(1)

    def consent(self, query: str = "", decision: str = "agree"):
        signed = self.signed_entry(query)
        response = self.client.post(
            reverse("survey:consent", args=[self.study.slug]),
            {"entry": signed, "decision": decision},
        )
        if decision == "agree" and response.status_code == 302:
            signed = response["Location"].split("/p/")[1].split("/")[0]
            self.participant = Participant.objects.get(
                token=token_unsign(signed, slug=self.study.slug)
            )
        return response

    def url(self, name: str, *extra) -> str:
        return reverse(
            f"survey:{name}",
            args=[self.study.slug, token_sign(self.participant), *extra],
        )

    def refresh(self) -> Participant:
        self.participant.refresh_from_db()
        return self.participant

    def memorise(self):
        backdate(self.participant)
        return self.client.post(self.url("memorise"))

    def listen(self):
        backdate(self.participant)
        return self.client.post(self.url("listen"))

    def answer(self, question: str, objects: list[str], none: bool = False):
        data = {"object": objects}
        if none:
            data["none"] = "1"
        return self.client.post(self.url("question", question), data)

    def answer_both(self, q1: str = "tube-1", q2: tuple[str, ...] = ("tube-1", "tube-2")):
        order = self.refresh().question_order
        pairs = [("q1", [q1]), ("q2", list(q2))]
        if order == "q2-first":
            pairs.reverse()
        for question, objects in pairs:
            response = self.answer(question, objects)
            assert response.status_code == 302, response.content
        return response

    def attention(self, passed: bool = True):
        from survey.selectors.steps import attention_options

        options = attention_options(self.refresh())
        index = options.index(None) if passed else next(i for i, o in enumerate(options) if o)
        return self.client.post(self.url("attention"), {"choice": index})

    def demographics(self, **overrides):
        data = {"age": 30, "gender": "female", "native_language": "English", **overrides}
        return self.client.post(self.url("demographics"), data)

    def complete(self, query: str = "", passed: bool = True):
        assert self.consent(query).status_code == 302
        assert self.memorise().status_code == 302
        assert self.listen().status_code == 302
        self.answer_both()
        assert self.attention(passed).status_code == 302
        response = self.demographics()
        assert response.status_code == 302
        assert self.refresh().state == State.COMPLETED
        return response
