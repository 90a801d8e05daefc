"""A rating item set up on a study: continuations, forms of the contract's shape, a walk."""

from survey.models import SurveyItems
from survey.services.continuations import (
    continuation_set,
    rating_setup_update,
    source_forms_replace,
)

TEMPLATE = "Now put {form} in the holder."
# The forms each source chooses for every object, as a finished run's choices hold them.
FORMS = {
    "rfs_tree": "that_N",
    "rfs_gh": "it",
    "rfs_majority": "the_N",
    "rfs_indefinite": "a_N",
    "human": "this_N",
}


def run_choices(study, *, forms=None, human_missing=()) -> list[dict]:
    """Return evaluation.json's referring_forms.choices for every cell and object of study.

    human_missing: (monologue, prefix) pairs where the speaker did not refer to the object.
    """
    forms = forms or FORMS
    choices = []
    for monologue in study.monologues.order_by("order"):
        for prefix in range(1, monologue.utterances.count() + 1):
            for obj in study.scene_objects.order_by("order"):
                mine = dict(forms)
                if (monologue.slug, prefix) in human_missing:
                    mine["human"] = None
                choices.append(
                    {
                        "monologue": monologue.slug,
                        "prefix": prefix,
                        "object": obj.slug,
                        "forms": mine,
                    }
                )
    return choices


def rating_set_up(
    study,
    *,
    items=SurveyItems.BOTH,
    sources=("rfs_tree", "rfs_indefinite", "human"),
    target="tube-1",
    noun="tube",
    human_missing=(),
) -> None:
    """Give every cell of study a continuation about target and take forms of every source."""
    rating_setup_update(study=study, items=items, sources=sources)
    for monologue in study.monologues.order_by("order"):
        for prefix in range(1, monologue.utterances.count() + 1):
            continuation_set(
                study=study,
                monologue=monologue.slug,
                prefix=prefix,
                target=target,
                noun=noun,
                template=TEMPLATE,
            )
    source_forms_replace(
        study=study,
        choices=run_choices(study, human_missing=human_missing),
        taken_from="model run 1",
    )
    # A study object that has read its settings before keeps them cached: read them afresh.
    study.refresh_from_db()
