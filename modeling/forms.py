"""The form that starts a model run and the one that picks two runs to compare."""

from django import forms

from modeling import selectors
from modeling.models import ModelRun
from modeling.services import MAX_BOOTSTRAP, MAX_SEED
from studies.models import Study


class ModelRunForm(forms.Form):
    alpha = forms.FloatField(
        min_value=0, initial=0.0, help_text="Additive smoothing of the table (0 = the paper's)."
    )
    # Optional, so a form posted without the newer fields still gives the earlier behaviour.
    ml_alpha = forms.FloatField(
        min_value=0,
        initial=0.0,
        required=False,
        label="ML smoothing",
        help_text="Dirichlet smoothing of the maximum-likelihood CSF (0 = maximum likelihood).",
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
    train_on = forms.ChoiceField(
        choices=ModelRun.TrainOn.choices,
        initial=ModelRun.TrainOn.THIS,
        required=False,
        label="Train on",
        widget=forms.RadioSelect,
    )
    train_studies = forms.ModelMultipleChoiceField(
        queryset=Study.objects.none(),
        required=False,
        to_field_name="slug",
        label="Other studies to train on",
        help_text="Studies with linguistic statuses and survey responses; the table transfers "
        "because it does not depend on the objects.",
        widget=forms.SelectMultiple(attrs={"size": 4}),
    )

    def __init__(self, *args, study: Study, **kwargs):
        super().__init__(*args, **kwargs)
        self.fields["train_studies"].queryset = selectors.training_studies(exclude=study)

    def clean_ml_alpha(self) -> float:
        value = self.cleaned_data["ml_alpha"]
        return 0.0 if value is None else value

    def clean_train_on(self) -> str:
        return self.cleaned_data["train_on"] or ModelRun.TrainOn.THIS

    def clean(self):
        data = super().clean()
        train_on, studies = data.get("train_on"), data.get("train_studies")
        if train_on is None or studies is None:
            return data
        if train_on == ModelRun.TrainOn.THIS and studies:
            self.add_error(
                "train_studies",
                "Other studies are only trained on with “Other studies” or “Both”: choose one "
                "of those, or clear the selection.",
            )
        elif train_on != ModelRun.TrainOn.THIS and not studies:
            self.add_error(
                "train_studies",
                "Choose at least one other study to train on."
                if self.fields["train_studies"].queryset.exists()
                else "No other study has linguistic statuses and survey responses to train on.",
            )
        return data


class CompareForm(forms.Form):
    a = forms.TypedChoiceField(coerce=int, label="Run A")
    b = forms.TypedChoiceField(coerce=int, label="Run B")

    def __init__(self, *args, runs, **kwargs):
        super().__init__(*args, **kwargs)
        choices = [(run.pk, f"#{run.pk}: {run.parameters_label}") for run in runs]
        self.fields["a"].choices = choices
        self.fields["b"].choices = choices
