"""Writes of a study's rating item: its continuations per cell, the sources, their forms."""

from collections.abc import Iterable, Mapping
from typing import Any

from django.db import transaction
from django.db.models import Count

from modeling.engine.forms import FORMS
from modeling.engine.wording import FORM_PLACEHOLDER, SAYABLE
from studies.models import Monologue, SceneObject, Study
from survey.errors import RatingProblems, shown
from survey.models import (
    Continuation,
    RatingSource,
    SourceForm,
    SurveyItems,
    SurveySettings,
)
from survey.services.settings import survey_settings_ensure

TEMPLATE_MAX = Continuation._meta.get_field("template").max_length
NOUN_MAX = Continuation._meta.get_field("noun").max_length
TAKEN_FROM_MAX = SourceForm._meta.get_field("taken_from").max_length


def continuation_problems(
    *, study: Study, monologue: Monologue | None, prefix: Any, target: str, noun: str, template: str
) -> list[str]:
    """Return what is wrong with a continuation of a cell of study (empty when it is valid)."""
    problems = []
    if monologue is None:
        problems.append("Unknown monologue.")
    elif not isinstance(prefix, int) or not 1 <= prefix <= monologue.utterances.count():
        problems.append(
            f"The prefix must be between 1 and {monologue.utterances.count()} "
            f"(the utterances of {monologue.slug}), not {shown(prefix)}."
        )
    return problems + wording_problems(study=study, target=target, noun=noun, template=template)


def wording_problems(*, study: Study, target: str, noun: str, template: str) -> list[str]:
    """Return what is wrong with a continuation's object, its name and its sentence."""
    problems = []
    if not study.scene_objects.filter(slug=target).exists():
        problems.append(f"The object must be one of the study's objects, not {shown(target)}.")
    if not noun.strip():
        problems.append("Give the object's name as the continuation says it (“tube”).")
    elif len(noun.strip()) > NOUN_MAX:
        problems.append(f"The object's name must be at most {NOUN_MAX} characters.")
    count = template.count(FORM_PLACEHOLDER)
    if count != 1:
        problems.append(
            f"The continuation must hold {FORM_PLACEHOLDER} exactly once, where the form goes "
            f"(it holds it {count} times)."
        )
    rest = template.replace(FORM_PLACEHOLDER, "")
    if "{" in rest or "}" in rest:
        problems.append(f"Only {FORM_PLACEHOLDER} may stand in braces in the continuation.")
    if not rest.strip():
        problems.append("The continuation needs words around the form.")
    if len(template.strip()) > TEMPLATE_MAX:
        problems.append(f"The continuation must be at most {TEMPLATE_MAX} characters.")
    return problems


@transaction.atomic
def continuation_set(
    *, study: Study, monologue: str, prefix: Any, target: str, noun: str, template: str
) -> Continuation:
    """Store the continuation that follows prefix of monologue, replacing the cell's earlier one."""
    found = study.monologues.filter(slug=monologue).first()
    problems = continuation_problems(
        study=study, monologue=found, prefix=prefix, target=target, noun=noun, template=template
    )
    if problems:
        raise RatingProblems(problems)
    continuation, _ = Continuation.objects.update_or_create(
        monologue=found,
        prefix=prefix,
        defaults={
            "study": study,
            "target": study.scene_objects.get(slug=target),
            "noun": " ".join(noun.split()),
            "template": " ".join(template.split()),
        },
    )
    return continuation


@transaction.atomic
def continuation_delete(*, study: Study, monologue: str, prefix: int) -> int:
    """Remove the continuation of a cell of study; return how many were removed (0 or 1)."""
    deleted, _ = Continuation.objects.filter(
        study=study, monologue__slug=monologue, prefix=prefix
    ).delete()
    return deleted


@transaction.atomic
def rating_setup_update(*, study: Study, items: str, sources: Iterable[str]) -> SurveySettings:
    """Store what the study's participants answer and which form sources the rating compares."""
    chosen = list(sources)
    problems = []
    if items not in SurveyItems.values:
        problems.append(f"Choose what participants answer, not {shown(items)}.")
    unknown = sorted(set(chosen) - set(RatingSource.values))
    if unknown:
        problems.append(f"Unknown form source: {', '.join(shown(s) for s in unknown)}.")
    if items in (SurveyItems.RATING, SurveyItems.BOTH) and len(set(chosen)) < 2:
        problems.append("Choose at least two form sources for the rating to compare.")
    if problems:
        raise RatingProblems(problems)
    settings = survey_settings_ensure(study=study)
    settings.items = items
    settings.rating_sources = [s for s in RatingSource.values if s in chosen]
    settings.save(update_fields=["items", "rating_sources"])
    return settings


def _choice_problems(index: int, choice: Any, monologues: Mapping, objects: Mapping) -> list[str]:
    where = f"choice {index + 1}"
    if not isinstance(choice, Mapping):
        return [f"{where}: not an object."]
    problems = []
    monologue = monologues.get(choice.get("monologue"))
    if monologue is None:
        problems.append(f"{where}: unknown monologue {shown(choice.get('monologue'))}.")
    prefix = choice.get("prefix")
    if not isinstance(prefix, int) or isinstance(prefix, bool) or prefix < 1:
        problems.append(f"{where}: the prefix must be a whole number from 1.")
    elif monologue is not None and prefix > monologue[1]:
        problems.append(f"{where}: {monologue[0].slug} has no prefix {prefix}.")
    if choice.get("object") not in objects:
        problems.append(f"{where}: unknown object {shown(choice.get('object'))}.")
    forms = choice.get("forms")
    if not isinstance(forms, Mapping):
        return [*problems, f"{where}: forms must be an object."]
    for source, form in forms.items():
        if source not in RatingSource.values:
            continue  # a model this version of the rating does not offer
        if form is not None and form not in FORMS:
            problems.append(f"{where}: {source} chose an unknown form {shown(form)}.")
    return problems


@transaction.atomic
def source_forms_replace(*, study: Study, choices: Iterable[Any], taken_from: str) -> int:
    """Replace the study's forms per (cell, object, source) with a run's choices.

    choices is the list of evaluation.json's ``referring_forms.choices``; a source without a
    form there (``human`` where the speaker did not refer to the object), or with a form that
    has no words (``other``), is left out of that cell (the rating page says so). Return the
    number of forms stored.
    """
    choices = list(choices)
    monologues = {
        m.slug: (m, m.n_utterances)
        for m in Monologue.objects.filter(study=study).annotate(n_utterances=Count("utterances"))
    }
    objects = {o.slug: o for o in SceneObject.objects.filter(study=study)}
    problems = [
        p for i, c in enumerate(choices) for p in _choice_problems(i, c, monologues, objects)
    ]
    if not taken_from.strip() or len(taken_from) > TAKEN_FROM_MAX:
        problems.append(f"Say where the forms come from in at most {TAKEN_FROM_MAX} characters.")
    if problems:
        raise RatingProblems(problems)
    rows: dict[tuple, SourceForm] = {}
    for choice in choices:
        monologue = monologues[choice["monologue"]][0]
        for source in RatingSource.values:
            form = choice["forms"].get(source)
            key = (monologue.pk, choice["prefix"], choice["object"], source)
            if form not in SAYABLE:
                continue
            rows[key] = SourceForm(
                study=study,
                monologue=monologue,
                prefix=choice["prefix"],
                target=objects[choice["object"]],
                source=source,
                form=form,
                taken_from=taken_from.strip(),
            )
    SourceForm.objects.filter(study=study).delete()
    SourceForm.objects.bulk_create(rows.values(), batch_size=1000)
    return len(rows)


@transaction.atomic
def continuations_fill(
    *, study: Study, target: str, noun: str, template: str, replace: bool = False
) -> int:
    """Give every cell of study the same continuation (only those without one, unless replace).

    Return how many cells got it; a continuation that breaks a rule is refused for all of them.
    """
    problems = wording_problems(study=study, target=target, noun=noun, template=template)
    if problems:
        raise RatingProblems(problems)
    have = set(Continuation.objects.filter(study=study).values_list("monologue_id", "prefix"))
    filled = 0
    monologues = Monologue.objects.filter(study=study).annotate(n=Count("utterances"))
    for monologue in monologues:
        for prefix in range(1, monologue.n + 1):
            if replace or (monologue.pk, prefix) not in have:
                continuation_set(
                    study=study,
                    monologue=monologue.slug,
                    prefix=prefix,
                    target=target,
                    noun=noun,
                    template=template,
                )
                filled += 1
    return filled
