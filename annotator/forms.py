"""Forms of the researcher's annotation pages."""

from django import forms

from annotator.models import AnnotationSettings
from studies.models import SceneObject, Study, Utterance


class AnnotationSettingsForm(forms.Form):
    max_topics = forms.IntegerField(
        min_value=1, max_value=10, label="Most topic mentions per utterance"
    )
    assignment_mode = forms.ChoiceField(
        choices=AnnotationSettings.AssignmentMode.choices, label="Assignment"
    )


class AdjudicationForm(forms.Form):
    monologue = forms.SlugField()
    utterance = forms.IntegerField(min_value=1)
    object = forms.SlugField()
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
