"""The forms of modeling: start a model run, pick two runs to compare, plan a study."""

from django import forms

from modeling import selectors
from modeling.cue_plans import CUE_PAIR, DEFAULT_CUE_STRENGTH
from modeling.engine.evaluation import MODELS
from modeling.engine.plan import RATING_DEFAULT_GRID
from modeling.models import ModelRun
from modeling.services.plans import (
    PLAN_DEFAULT_GRID,
    PLAN_DEFAULT_REPLICATES,
    PLAN_MAX_DESIGNS,
    PLAN_MAX_GRID_POINTS,
    PLAN_MAX_PER_CELL,
    PLAN_MAX_REPLICATES,
    PLAN_MAX_SIMULATIONS,
)
from modeling.services.runs import MAX_BOOTSTRAP, MAX_SEED
from studies.models import Study
from survey.models import RatingSource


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
        self.fields["source"].initial = selectors.default_source(study=study)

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


def _pairs() -> list[tuple[str, str]]:
    # The filters first, so that a pair reads "filter vs baseline" (csf_ml vs fsm).
    models = sorted(MODELS, key=lambda m: not m.startswith("csf"))
    pairs = [f"{a}:{b}" for i, a in enumerate(models) for b in models[i + 1 :]]
    # Does adding cues help? The simulator draws cues; a pilot run needs a study with cues.
    pairs.append(":".join(CUE_PAIR))
    return [(p, p.replace(":", " vs ")) for p in pairs]


class PlanForm(forms.Form):
    source = forms.ChoiceField(label="Pilot")
    grid = forms.CharField(
        initial=", ".join(map(str, PLAN_DEFAULT_GRID)),
        label="Participants per cell",
        help_text=(
            f"Sizes to simulate, comma-separated (at most {PLAN_MAX_GRID_POINTS}, each at most "
            f"{PLAN_MAX_PER_CELL})."
        ),
    )
    replicates = forms.IntegerField(
        min_value=1,
        max_value=PLAN_MAX_REPLICATES,
        initial=PLAN_DEFAULT_REPLICATES,
        help_text=(
            f"Simulated studies per size and design (sizes times replicates times designs at "
            f"most {PLAN_MAX_SIMULATIONS})."
        ),
    )
    pair = forms.ChoiceField(
        choices=_pairs(),
        initial="csf_uniform:fsm",
        label="Models compared",
        help_text=(
            "csf_ml refits every fold of every simulated study from several starts, a few "
            "seconds each: such a plan takes minutes, and its page shows how far it has got."
        ),
    )
    power = forms.FloatField(
        min_value=0.5, max_value=0.99, initial=0.8, label="Target power", help_text="0.5 to 0.99."
    )
    cue_strength = forms.FloatField(
        min_value=0,
        max_value=1,
        required=False,
        initial=DEFAULT_CUE_STRENGTH,
        label="How strongly the crowd reacts to cues",
        help_text=(
            "For csf_mm_ml vs csf_ml from the simulator: 0 (the crowd ignores gaze and "
            "gestures) to 1; a pilot run's crowd reacted as it did."
        ),
    )
    seed = forms.IntegerField(
        min_value=0,
        max_value=MAX_SEED,
        initial=0,
        label="Crowd seed",
        help_text="Draws the simulated participants' answers.",
    )
    design_seed = forms.IntegerField(
        min_value=0,
        max_value=MAX_SEED,
        required=False,
        label="Design seed",
        help_text=(
            "The simulator only: draws the simulated study's annotations, and so its design "
            "(blank is 0). A pilot run's design is its own."
        ),
    )
    designs = forms.IntegerField(
        min_value=1,
        max_value=PLAN_MAX_DESIGNS,
        initial=1,
        required=False,
        label="Designs",
        help_text=(
            f"The simulator only (1 to {PLAN_MAX_DESIGNS}): average the power over this many "
            "designs (design seeds d, d + 1, …), so that its interval covers how designs differ "
            "as well as how crowds do."
        ),
    )

    def __init__(self, *args, runs, **kwargs):
        super().__init__(*args, **kwargs)
        choices = [("simulator", "The simulator's defaults (the paper's shape)")]
        choices += [(str(run.pk), f"Run #{run.pk}: {run.parameters_label}") for run in runs]
        self.fields["source"].choices = choices
        if runs:
            self.fields["source"].initial = str(runs[0].pk)

    def clean_grid(self) -> list[int]:
        text = self.cleaned_data["grid"]
        try:
            grid = [int(part) for part in text.replace(" ", "").split(",") if part]
        except ValueError:
            raise forms.ValidationError(
                "Give whole numbers separated by commas, e.g. 2, 4, 8."
            ) from None
        if not grid:
            raise forms.ValidationError("Give at least one number of participants per cell.")
        if min(grid) < 1:
            raise forms.ValidationError("Every size must be at least 1 participant per cell.")
        if sorted(set(grid)) != grid:
            raise forms.ValidationError("Give the sizes in increasing order, without repeats.")
        return grid

    def clean_pair(self) -> list[str]:
        return self.cleaned_data["pair"].split(":")

    def clean_designs(self) -> int:
        designs = self.cleaned_data["designs"]
        return 1 if designs is None else designs

    def clean_cue_strength(self) -> float:
        strength = self.cleaned_data["cue_strength"]
        return DEFAULT_CUE_STRENGTH if strength is None else strength


class RatingFormsForm(forms.Form):
    """The model run whose form choices the rating item takes."""

    run = forms.IntegerField(min_value=1)


RATING_PLAN_MAX_REPLICATES = 200
RATING_PLAN_MAX_GRID_POINTS = 8
RATING_PLAN_MAX_PER_CELL = 200


class RatingPlanForm(forms.Form):
    """The rating comparison's plan: a pilot's mean per source and spread, the sizes to try."""

    grid = forms.CharField(
        initial=", ".join(map(str, RATING_DEFAULT_GRID)),
        label="Participants per cell",
        help_text=(
            f"Sizes to simulate, comma-separated (at most {RATING_PLAN_MAX_GRID_POINTS}, each at "
            f"most {RATING_PLAN_MAX_PER_CELL}); they are split over the sources."
        ),
    )
    sd = forms.FloatField(
        min_value=0.1, max_value=6, initial=1.5, label="Spread of the ratings (SD)"
    )
    cell_sd = forms.FloatField(
        min_value=0, max_value=6, initial=0.0, label="Spread between cells (SD)"
    )
    a = forms.ChoiceField(choices=RatingSource.choices, label="Source a")
    b = forms.ChoiceField(choices=RatingSource.choices, label="Source b")
    replicates = forms.IntegerField(min_value=1, max_value=RATING_PLAN_MAX_REPLICATES, initial=100)
    power = forms.FloatField(min_value=0.5, max_value=0.99, initial=0.8, label="Target power")
    seed = forms.IntegerField(min_value=0, max_value=MAX_SEED, initial=0)

    def __init__(self, *args, pilot: dict, **kwargs):
        super().__init__(*args, **kwargs)
        # One mean per source the study compares, from its ratings so far where it has some.
        for source, mean in pilot["means"].items():
            self.fields[f"mean_{source}"] = forms.FloatField(
                min_value=1, max_value=7, initial=round(mean, 2), label=f"Mean rating of {source}"
            )
        self.fields["sd"].initial = round(pilot["sd"], 2)
        sources = list(pilot["means"])
        if len(sources) >= 2:
            self.fields["a"].initial, self.fields["b"].initial = sources[0], sources[1]

    def clean_grid(self) -> list[int]:
        text = self.cleaned_data["grid"]
        try:
            grid = [int(part) for part in text.replace(" ", "").split(",") if part]
        except ValueError:
            raise forms.ValidationError(
                "Give whole numbers separated by commas, e.g. 3, 6, 12."
            ) from None
        if not grid or len(grid) > RATING_PLAN_MAX_GRID_POINTS:
            raise forms.ValidationError(
                f"Give 1 to {RATING_PLAN_MAX_GRID_POINTS} numbers of participants per cell."
            )
        if min(grid) < 1 or max(grid) > RATING_PLAN_MAX_PER_CELL:
            raise forms.ValidationError(
                f"Every size must be 1 to {RATING_PLAN_MAX_PER_CELL} participants per cell."
            )
        if sorted(set(grid)) != grid:
            raise forms.ValidationError("Give the sizes in increasing order, without repeats.")
        return grid

    def means(self) -> dict[str, float]:
        """Return the pilot's mean rating per source, as cleaned."""
        return {
            name.removeprefix("mean_"): value
            for name, value in self.cleaned_data.items()
            if name.startswith("mean_")
        }
