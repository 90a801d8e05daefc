"""The forms of the Prolific link: the API token, and how the Prolific study recruits and pays."""

from decimal import Decimal

from django import forms

from survey.prolific.models import Decision
from survey.prolific.setup import DESCRIPTION_MAX, MINUTES_MAX, TOKEN_MAX


class ProlificTokenForm(forms.Form):
    prefix = "prolific"

    token = forms.CharField(
        label="Prolific API token",
        max_length=TOKEN_MAX,
        strip=True,
        widget=forms.PasswordInput(render_value=False, attrs={"autocomplete": "off"}),
        help_text="From Prolific: Settings, API tokens. Stored encrypted; never shown again.",
    )


class ProlificSetupForm(forms.Form):
    name = forms.CharField(label="Title on Prolific", max_length=120)
    description = forms.CharField(
        label="Description for participants",
        max_length=DESCRIPTION_MAX,
        widget=forms.Textarea(attrs={"rows": 4}),
    )
    estimated_minutes = forms.IntegerField(
        label="Estimated minutes", min_value=1, max_value=MINUTES_MAX
    )
    reward = forms.DecimalField(
        label="Reward per submission",
        max_digits=7,
        decimal_places=2,
        min_value=Decimal("0.01"),
        max_value=Decimal("1000"),
        help_text="In the Prolific account's currency (pounds or dollars); at least 6.00 an hour.",
    )
    bonus = forms.DecimalField(
        label="Bonus per valid complete",
        max_digits=7,
        decimal_places=2,
        min_value=Decimal("0"),
        max_value=Decimal("1000"),
        initial=Decimal("0"),
        help_text="0: no bonus. Paid once per participant after approval.",
    )
    excluded_action = forms.ChoiceField(
        label="Excluded (failed the scene check)",
        choices=Decision.choices,
        help_text="Prolific allows no rejection for a memory check: approve is the fair choice.",
    )
    technical_action = forms.ChoiceField(
        label="Technical problem (the audio did not play)", choices=Decision.choices
    )
