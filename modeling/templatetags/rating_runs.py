"""The rating set-up's "take forms from run N" button, drawn with the study's finished runs."""

from django import template

from modeling import selectors

register = template.Library()


@register.inclusion_tag("modeling/_rating_forms_button.html", takes_context=True)
def rating_forms_button(context, study) -> dict:
    """Offer the study's finished runs, the researcher's own latest first chosen."""
    user = context["request"].user
    runs = [run for run in selectors.model_runs_for_study(study=study) if run.is_finished]
    mine = next((run for run in runs if run.created_by_id == user.pk), None)
    chosen = mine or (runs[0] if runs else None)
    return {"study": study, "runs": runs, "chosen": chosen, "csrf_token": context.get("csrf_token")}
