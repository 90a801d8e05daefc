"""The form that starts a model run and the one that picks two runs to compare."""

from django import forms

from modeling.models import ModelRun
from modeling.services import MAX_BOOTSTRAP, MAX_SEED


class ModelRunForm(forms.Form):
    alpha = forms.FloatField(
        min_value=0, initial=0.0, help_text="Additive smoothing of the table (0 = the paper's)."
    )
    fsm = forms.ChoiceField(choices=ModelRun.Fsm.choices, initial="W", label="FSM variant")
    q1_only = forms.ChoiceField(
        choices=ModelRun.Q1Only.choices,
        initial="in_focus",
        label="Object chosen for Q1 but not in Q2",
    )
    source = forms.ChoiceField(
        choices=ModelRun.Source.choices, initial="gold", label="Linguistic statuses"
    )
    seed = forms.IntegerField(
        min_value=0, max_value=MAX_SEED, initial=0, help_text="Seeds the random baseline."
    )
    bootstrap = forms.IntegerField(
        min_value=0,
        max_value=MAX_BOOTSTRAP,
        initial=1000,
        help_text="Sequence bootstrap replicates.",
    )


class CompareForm(forms.Form):
    a = forms.TypedChoiceField(coerce=int, label="Run A")
    b = forms.TypedChoiceField(coerce=int, label="Run B")

    def __init__(self, *args, runs, **kwargs):
        super().__init__(*args, **kwargs)
        choices = [(run.pk, f"#{run.pk}: {run.parameters_label}") for run in runs]
        self.fields["a"].choices = choices
        self.fields["b"].choices = choices
