"""Forms of the researcher's annotation pages."""

import re

from django import forms

from annotator.models import AnnotationSettings, Assignment, Submission
from modeling.engine.cues import CUE_STATUSES
from studies.models import Monologue, SceneObject, Study, Utterance
from studies.validators import integer_bounds


class AnnotationSettingsForm(forms.Form):
    max_topics = forms.IntegerField(
        min_value=1, max_value=10, label="Most topic mentions per utterance"
    )
    assignment_mode = forms.ChoiceField(
        choices=AnnotationSettings.AssignmentMode.choices, label="Assignment"
    )
    suggestions = forms.BooleanField(
        required=False,
        label="Suggest likely mentions",
        help_text=AnnotationSettings._meta.get_field("suggestions").help_text,
    )


class AdjudicationForm(forms.Form):
    monologue = forms.SlugField(max_length=Monologue._meta.get_field("slug").max_length)
    utterance = forms.IntegerField(**{**integer_bounds(Utterance, "order"), "min_value": 1})
    object = forms.SlugField(max_length=SceneObject._meta.get_field("slug").max_length)
    status = forms.ChoiceField(
        choices=[("N", "N"), ("M", "M"), ("T", "T"), ("", "no gold")], required=False
    )

    def __init__(self, *args, study: Study, **kwargs):
        super().__init__(*args, **kwargs)
        self.study = study

    def clean(self):
        data = super().clean()
        if self.errors:
            return data
        data["utterance_obj"] = Utterance.objects.filter(
            monologue__study=self.study, monologue__slug=data["monologue"], order=data["utterance"]
        ).first()
        if data["utterance_obj"] is None:
            raise forms.ValidationError("No such utterance in this study.")
        data["object_obj"] = SceneObject.objects.filter(
            study=self.study, slug=data["object"]
        ).first()
        if data["object_obj"] is None:
            raise forms.ValidationError("No such object in this study.")
        return data


class ReopenForm(forms.Form):
    """Which of the study's submissions to reopen."""

    submission = forms.ModelChoiceField(
        queryset=Submission.objects.none(),
        error_messages={"invalid_choice": "No such submission in this study."},
    )

    def __init__(self, *args, study: Study, **kwargs):
        super().__init__(*args, **kwargs)
        self.fields["submission"].queryset = Submission.objects.filter(
            monologue__study=study
        ).select_related("annotator", "monologue")


# Digits bounded before int(), which refuses a string of over 4,300 digits with a ValueError.
PAIR = re.compile(r"([0-9]{1,19}):([0-9]{1,19})")


class AssignmentPairsField(forms.Field):
    """The ticked boxes of the assignment matrix, each "annotator id:monologue id"."""

    widget = forms.MultipleHiddenInput

    def to_python(self, value) -> list[tuple[int, int]]:
        limits = (integer_bounds(Assignment, "annotator"), integer_bounds(Assignment, "monologue"))
        pairs = []
        for item in value or []:
            match = PAIR.fullmatch(item)
            pair = tuple(int(part) for part in match.groups()) if match else ()
            if not pair or any(
                not bounds["min_value"] <= part <= bounds["max_value"]
                for part, bounds in zip(pair, limits, strict=True)
            ):
                raise forms.ValidationError(f"Bad assignment {item!r}.")
            pairs.append(pair)
        return pairs


class AssignmentsForm(forms.Form):
    pair = AssignmentPairsField(required=False)


class CueAdjudicationForm(forms.Form):
    """A decided cue status of one step x object, the monologue and object named by slug."""

    monologue = forms.SlugField(max_length=Monologue._meta.get_field("slug").max_length)
    step = forms.IntegerField(min_value=1, max_value=2**31 - 1)
    object = forms.SlugField(max_length=SceneObject._meta.get_field("slug").max_length)
    status = forms.ChoiceField(
        choices=[(s, s) for s in CUE_STATUSES] + [("", "no decision")], required=False
    )

    def __init__(self, *args, study: Study, **kwargs):
        super().__init__(*args, **kwargs)
        self.study = study

    def clean(self):
        data = super().clean()
        if self.errors:
            return data
        data["monologue_obj"] = Monologue.objects.filter(
            study=self.study, slug=data["monologue"]
        ).first()
        if data["monologue_obj"] is None:
            raise forms.ValidationError("No such monologue in this study.")
        data["object_obj"] = SceneObject.objects.filter(
            study=self.study, slug=data["object"]
        ).first()
        if data["object_obj"] is None:
            raise forms.ValidationError("No such object in this study.")
        return data
