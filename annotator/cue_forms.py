"""Forms of the cue layer's settings: the layers, who marks cues, the study's cue kinds."""

from django import forms

from annotator import cue_selectors, selectors
from annotator.models import AnnotationSettings, CueKind
from studies.models import Study


class CueLayersForm(forms.Form):
    layers = forms.ChoiceField(
        choices=AnnotationSettings.Layers.choices, label="What annotators mark"
    )
    cue_annotators_mode = forms.ChoiceField(
        choices=AnnotationSettings.CueAnnotators.choices, label="Who marks cues"
    )
    cue_annotators = forms.ModelMultipleChoiceField(
        queryset=selectors.annotator_users(),
        required=False,
        widget=forms.CheckboxSelectMultiple,
        label="The chosen cue annotators",
        help_text="Read when only the chosen annotators mark cues; each needs the monologue too.",
        error_messages={"invalid_choice": "%(value)s is not an annotator."},
    )


class CueKindForm(forms.Form):
    name = forms.CharField(
        max_length=CueKind._meta.get_field("name").max_length,
        label="New kind of cue",
        help_text="For example “holds up” or “nods at”.",
    )
    counts_as = forms.ChoiceField(
        choices=CueKind.CountsAs.choices,
        label="Counts as",
        initial=CueKind.CountsAs.GESTURE,
        help_text="What the Cognitive Status Filter sees of it.",
    )


class CueKindRemoveForm(forms.Form):
    kind = forms.ModelChoiceField(
        queryset=CueKind.objects.none(),
        error_messages={"invalid_choice": "No such cue kind in this study."},
    )

    def __init__(self, *args, study: Study, **kwargs):
        super().__init__(*args, **kwargs)
        self.fields["kind"].queryset = cue_selectors.cue_kinds_of(study=study)
