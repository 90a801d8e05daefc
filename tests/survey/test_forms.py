"""A participant's post that its form cannot read is refused with that form's own message."""

import pytest
from django.http import QueryDict
from django.urls import reverse

from survey.errors import StepError
from survey.forms import (
    AnswerForm,
    AttentionForm,
    AudioCheckForm,
    ConsentForm,
    TechnicalProblemForm,
)
from survey.models import State
from survey.services.participants import demographics_problems
from tests.survey.factories import Walker
from tests.survey.test_participant_pages import one_cell, walker_at


@pytest.mark.parametrize(
    ("form", "data", "message"),
    [
        (
            ConsentForm,
            {"entry": "x", "decision": "maybe"},
            "Choose whether you agree to take part.",
        ),
        (AudioCheckForm, {"word": "banana"}, "Choose one of the four words."),
        (AttentionForm, {"choice": "-1"}, "Choose one of the pictures."),
        (TechnicalProblemForm, {"utterance": "0"}, "The report could not be read."),
    ],
)
def test_a_post_the_form_cannot_read_raises_its_refusal(form, data, message):
    with pytest.raises(StepError) as raised:
        form.posted(data)
    assert raised.value.message == message


def test_an_answer_form_reads_any_objects_for_the_service_to_check():
    posted = AnswerForm.posted(QueryDict("object=no-such-object&object=tube-1&none=1"))
    assert posted == {"object": ["no-such-object", "tube-1"], "none": True}


@pytest.mark.django_db
def test_a_consent_without_a_decision_is_refused_on_the_error_page(demo_study):
    one_cell(demo_study)
    walker = Walker(demo_study)
    signed = walker.signed_entry()
    response = walker.client.post(
        reverse("survey:consent", args=[demo_study.slug]), {"entry": signed}
    )
    assert response.status_code == 400
    assert "Choose whether you agree to take part." in response.content.decode()


@pytest.mark.django_db
def test_an_unreadable_problem_report_is_refused_and_changes_nothing(demo_study):
    walker = walker_at(demo_study, "listen")
    response = walker.client.post(walker.url("technical-problem"), {"utterance": "0"})
    assert response.status_code == 400
    assert "The report could not be read." in response.content.decode()
    assert walker.refresh().state == State.LISTEN


@pytest.mark.django_db
def test_an_unreadable_word_of_the_sound_check_is_refused(demo_study):
    walker = walker_at(demo_study, "memorise", audio_check=True)
    assert walker.refresh().state == State.AUDIO_CHECK
    response = walker.client.post(walker.url("audio-check"), {"word": "banana"})
    assert response.status_code == 400
    assert "Choose one of the four words." in response.content.decode()
    assert walker.refresh().audio_check_attempts == 0


def test_demographics_out_of_range_are_each_named():
    problems = demographics_problems(age=17, gender="other", native_language="  ")
    assert problems == [
        "Age must be between 18 and 100.",
        "Choose one of the gender options.",
        "Enter your native language.",
    ]
    assert demographics_problems(age=30, gender="female", native_language="Welsh") == []
