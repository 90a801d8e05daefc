"""Pages of annotation: the annotator's progress and monologue pages, the researcher's pages."""

import io
import json

from django.contrib import messages
from django.core.exceptions import ValidationError
from django.http import Http404, HttpRequest, HttpResponse, QueryDict
from django.shortcuts import get_object_or_404, redirect, render
from django.urls import reverse
from django.views.decorators.http import require_POST

from annotator import (
    cue_agreement,
    cue_selectors,
    cues,
    exports,
    presenters,
    selectors,
    services,
)
from annotator.api import monologue_state, next_monologue_link
from annotator.cue_forms import CueKindForm, CueLayersForm
from annotator.forms import AdjudicationForm, AnnotationSettingsForm, AssignmentsForm, ReopenForm
from annotator.guidelines import render_guidelines
from annotator.models import AnnotationSettings
from core.roles import annotator_required
from modeling.engine import paper
from modeling.engine.cues import CUE_STATUSES
from studies.access import study_required
from studies.models import Monologue, SceneObject, Study
from studies.presenters import scene_drawing
from studies.selectors import monologue_timing


def _object_rows(objects: list[SceneObject]) -> list[dict]:
    keys = "1234567890"
    return [
        {
            "id": obj.id,
            "slug": obj.slug,
            "label": obj.label,
            "colour": obj.colour,
            "key": keys[index] if index < len(keys) else "",
            "polygon": obj.polygon,
        }
        for index, obj in enumerate(objects)
    ]


def _cue_layer(*, user, monologue: Monologue, timing: dict | None) -> dict | None:
    """Return what the page's cue lane needs, or None when the user marks no cues here."""
    if not cue_selectors.monologue_cues_allowed(annotator=user, monologue=monologue):
        return None
    kinds = cues.cue_kinds_ensure(study=monologue.study)
    return {
        # Without word timing there is nothing to snap to, and readiness says so.
        "ready": timing is not None,
        "kinds": [{"id": k.id, "name": k.name, "countsAs": k.counts_as} for k in kinds],
        "duration": timing["recording"]["duration"] if timing else 0,
        "media": timing["recording"] if timing else None,
        "utterances": timing["utterances"] if timing else [],
        "api": {
            "cues": reverse("annotator:api-monologue-cues", args=[monologue.id]),
            "cue": reverse("annotator:api-cue", args=[0]).replace("/0/", "/{id}/"),
        },
    }


@annotator_required
def progress(request: HttpRequest, slug: str) -> HttpResponse:
    """List the annotator's monologues of a study with their states."""
    study = get_object_or_404(Study, slug=slug)
    rows = selectors.monologue_progress(annotator=request.user, study=study)
    return render(
        request,
        "annotator/progress.html",
        {"study": study, "rows": rows, "guidelines": render_guidelines(study.guidelines)},
    )


@annotator_required
def annotate(request: HttpRequest, slug: str, monologue: str) -> HttpResponse:
    """Show the annotation page of one monologue."""
    study = get_object_or_404(Study, slug=slug)
    found = get_object_or_404(Monologue, study=study, slug=monologue)
    if not selectors.monologue_is_assigned(annotator=request.user, monologue=found):
        raise Http404("No such monologue.")
    scene = getattr(study, "scene", None)
    objects = list(study.scene_objects.order_by("order"))
    settings_ = selectors.annotation_settings_for(study=study)
    timing = monologue_timing(monologue=found)
    mentions_on = cue_selectors.study_has_mention_layer(study=study)
    data = {
        "monologue": found.id,
        "user": request.user.pk,
        "maxTopics": settings_.max_topics,
        "suggestions": settings_.suggestions and mentions_on,
        "mentionsLayer": mentions_on,
        "cueLayer": _cue_layer(user=request.user, monologue=found, timing=timing),
        "objects": _object_rows(objects),
        "utterances": [
            {"id": u.id, "order": u.order, "text": u.text}
            for u in found.utterances.order_by("order")
        ],
        "api": {
            "mentions": reverse("annotator:api-mention-create"),
            "mention": reverse("annotator:api-mention", args=[0]).replace("/0/", "/{id}/"),
            "state": reverse("annotator:api-monologue-mentions", args=[found.id]),
            "undo": reverse("annotator:api-undo", args=[found.id]),
            "redo": reverse("annotator:api-redo", args=[found.id]),
            "checks": reverse("annotator:api-checks", args=[found.id]),
            "submit": reverse("annotator:api-submit", args=[found.id]),
            "suggestions": reverse("annotator:api-suggestions", args=[found.id]),
            "reject": reverse("annotator:api-suggestion-reject"),
        },
        "initial": monologue_state(annotator=request.user, monologue=found),
        "next": next_monologue_link(annotator=request.user, monologue=found),
    }
    return render(
        request,
        "annotator/annotate.html",
        {
            "study": study,
            "monologue": found,
            "scene": scene,
            "scene_objects": scene_drawing(scene=scene, objects=objects) if scene else [],
            "objects": data["objects"],
            "utterances": data["utterances"],
            "data": data,
            "guidelines": render_guidelines(study.guidelines),
            "progress_url": reverse("annotator:progress", args=[study.slug]),
            "note_max_length": services.NOTE_MAX_LENGTH,
            "timing": timing,
            "cue_layer": data["cueLayer"],
            "cues_only": not mentions_on,
        },
    )


@study_required
def agreement(request: HttpRequest, slug: str) -> HttpResponse:
    """Show agreement figures and the disagreement list with adjudication."""
    study = get_object_or_404(Study, slug=slug)
    monologue = request.GET.get("monologue") or None
    scene_object = request.GET.get("object") or None
    show = request.GET.get("show", "disagreements")
    # Read once, for the items, the spans, the kappas and the priming figures alike.
    annotations = selectors.SubmittedAnnotations(study)
    items = selectors.agreement_items(
        study=study, monologue=monologue, scene_object=scene_object, annotations=annotations
    )
    spans = selectors.spans_by_item(study=study, annotations=annotations)
    annotators = sorted({name for names in annotations.submitted.values() for name in names})
    items = [
        {**item, "columns": presenters.agreement_columns(item, spans, annotators)}
        for item in presenters.agreement_items_shown(items, spans, show)
    ]
    return render(
        request,
        "annotator/agreement.html",
        {
            "study": study,
            "summary": selectors.agreement_summary(study=study, annotations=annotations),
            "priming": selectors.suggestion_priming(study=study, annotations=annotations),
            "paper_kappa": paper.FLEISS_KAPPA,
            "items": items,
            "annotators": annotators,
            "monologues": study.monologues.order_by("order"),
            "objects": study.scene_objects.order_by("order"),
            "filters": {"monologue": monologue or "", "object": scene_object or "", "show": show},
            "query": request.GET.urlencode(),
            "history": selectors.adjudication_history(study=study)[:50],
            **_cue_agreement_context(study, monologue, scene_object),
        },
    )


def _cue_agreement_context(study: Study, monologue: str | None, scene_object: str | None) -> dict:
    study_cues = cue_agreement.StudyCues(study)
    return {
        "cue_summary": cue_agreement.cue_agreement_summary(study=study, cues=study_cues),
        "cue_items": cue_agreement.cue_disagreements(
            study=study, cues=study_cues, monologue=monologue, scene_object=scene_object
        ),
        "cue_statuses": CUE_STATUSES,
        "cue_history": cue_agreement.cue_adjudication_history(study=study)[:50],
    }


def form_errors(form) -> str:
    """Return a form's errors as one line for a message."""
    return " ".join(e for errors in form.errors.values() for e in errors)


def _back_to_agreement(request: HttpRequest, study: Study, *, anchor: str = "") -> HttpResponse:
    # The page's filters, sent back as they came; decoded and encoded again, so that the
    # redirect carries nothing but a query string.
    query = QueryDict(request.POST.get("query", "")).urlencode()
    url = reverse("annotator:agreement", args=[study.slug])
    url = f"{url}?{query}" if query else url
    return redirect(f"{url}#{anchor}" if anchor else url)


@require_POST
@study_required
def adjudicate(request: HttpRequest, slug: str) -> HttpResponse:
    """Record the gold status of one item."""
    study = get_object_or_404(Study, slug=slug)
    form = AdjudicationForm(request.POST, study=study)
    if not form.is_valid():
        messages.error(request, form_errors(form))
        return _back_to_agreement(request, study)
    try:
        services.adjudication_set(
            utterance=form.cleaned_data["utterance_obj"],
            scene_object=form.cleaned_data["object_obj"],
            status=form.cleaned_data["status"],
            user=request.user,
        )
    except ValidationError as error:
        messages.error(request, " ".join(error.messages))
    return _back_to_agreement(request, study)


@require_POST
@study_required
def accept_majority(request: HttpRequest, slug: str) -> HttpResponse:
    """Make the majority label gold for every item that has one and no gold yet."""
    study = get_object_or_404(Study, slug=slug)
    count = services.adjudication_accept_majority(study=study, user=request.user)
    messages.success(request, f"Gold set from the majority for {count} item(s).")
    return _back_to_agreement(request, study)


@study_required
def manage(request: HttpRequest, slug: str) -> HttpResponse:
    """Show and change the study's annotation settings, assignments and submissions."""
    study = get_object_or_404(Study, slug=slug)
    current = selectors.annotation_settings_for(study=study)
    form = AnnotationSettingsForm(
        request.POST if request.method == "POST" else None,
        initial={
            "max_topics": current.max_topics,
            "assignment_mode": current.assignment_mode,
            "suggestions": current.suggestions,
        },
    )
    if request.method == "POST" and form.is_valid():
        services.annotation_settings_update(study=study, **form.cleaned_data)
        messages.success(request, "Annotation settings saved.")
        return redirect("annotator:manage", study.slug)
    annotators = list(selectors.annotator_users())
    monologues = list(study.monologues.order_by("order"))
    assigned = selectors.assignment_pairs(study=study)
    submissions = selectors.submission_table(study=study)
    matrix = [
        {
            "annotator": user,
            "cells": [
                {
                    "monologue": m,
                    "assigned": (user.id, m.id) in assigned,
                    "submission": submissions.get((user.id, m.id)),
                }
                for m in monologues
            ],
        }
        for user in annotators
    ]
    return render(
        request,
        "annotator/manage.html",
        {
            "study": study,
            "form": form,
            "matrix": matrix,
            "monologues": monologues,
            "settings": current,
            "n_explicit": len(assigned),
            "explicit_label": AnnotationSettings.AssignmentMode.EXPLICIT.label,
            "layers_form": CueLayersForm(
                initial={
                    "layers": current.layers,
                    "cue_annotators_mode": current.cue_annotators_mode,
                    "cue_annotators": list(current.cue_annotators.all()) if current.pk else [],
                }
            ),
            "kind_form": CueKindForm(),
            "cue_kinds": cues.cue_kinds_ensure(study=study),
            "default_kinds": dict(cue_selectors.DEFAULT_CUE_KINDS),
        },
    )


@require_POST
@study_required
def assignments_save(request: HttpRequest, slug: str) -> HttpResponse:
    """Replace the study's explicit assignments with the ticked boxes."""
    study = get_object_or_404(Study, slug=slug)
    form = AssignmentsForm(request.POST)
    if not form.is_valid():
        messages.error(request, form_errors(form))
        return redirect("annotator:manage", study.slug)
    pairs = form.cleaned_data["pair"]
    try:
        services.assignments_replace(study=study, pairs=pairs)
    except ValidationError as error:
        messages.error(request, " ".join(error.messages))
    else:
        messages.success(request, f"{len(pairs)} assignment(s) saved.")
    return redirect("annotator:manage", study.slug)


@require_POST
@study_required
def reopen(request: HttpRequest, slug: str) -> HttpResponse:
    """Reopen an annotator's submitted monologue."""
    study = get_object_or_404(Study, slug=slug)
    form = ReopenForm(request.POST, study=study)
    if not form.is_valid():
        messages.error(request, form_errors(form))
        return redirect("annotator:manage", study.slug)
    submission = form.cleaned_data["submission"]
    try:
        services.submission_reopen(
            annotator=submission.annotator, monologue=submission.monologue, by=request.user
        )
    except ValidationError as error:
        messages.error(request, " ".join(error.messages))
    else:
        messages.success(
            request,
            f"{submission.monologue.title} reopened for {submission.annotator.get_username()}.",
        )
    return redirect("annotator:manage", study.slug)


def _download(content: str, filename: str, content_type: str) -> HttpResponse:
    response = HttpResponse(content, content_type=content_type)
    response["Content-Disposition"] = f'attachment; filename="{filename}"'
    return response


@study_required
def export_annotations(request: HttpRequest, slug: str) -> HttpResponse:
    """Download annotations.csv."""
    study = get_object_or_404(Study, slug=slug)
    out = io.StringIO()
    exports.write_annotations_csv(study=study, out=out)
    return _download(out.getvalue(), f"{study.slug}-annotations.csv", "text/csv; charset=utf-8")


@study_required
def export_linguistic(request: HttpRequest, slug: str) -> HttpResponse:
    """Download linguistic.csv (the annotators' mean, or with gold where set)."""
    study = get_object_or_404(Study, slug=slug)
    source = "gold" if request.GET.get("source") == "gold" else "mean"
    out = io.StringIO()
    exports.write_linguistic_csv(study=study, out=out, source=source)
    # Both tables may be saved into one folder: the name says which is which.
    filename = f"{study.slug}-linguistic-{source}.csv"
    return _download(out.getvalue(), filename, "text/csv; charset=utf-8")


@study_required
def export_cues(request: HttpRequest, slug: str) -> HttpResponse:
    """Download cues.csv (step 22's cue distributions; with source=gold, decisions one-hot)."""
    study = get_object_or_404(Study, slug=slug)
    gold = request.GET.get("source") == "gold"
    out = io.StringIO()
    exports.write_cues_csv(study=study, out=out, source="gold" if gold else "mean")
    filename = f"{study.slug}-cues-gold.csv" if gold else f"{study.slug}-cues.csv"
    return _download(out.getvalue(), filename, "text/csv; charset=utf-8")


@study_required
def export_cue_intervals(request: HttpRequest, slug: str) -> HttpResponse:
    """Download cue_intervals.csv (every counting interval, per annotator or import)."""
    study = get_object_or_404(Study, slug=slug)
    out = io.StringIO()
    exports.write_cue_intervals_csv(study=study, out=out)
    return _download(out.getvalue(), f"{study.slug}-cue_intervals.csv", "text/csv; charset=utf-8")


@study_required
def export_agreement(request: HttpRequest, slug: str) -> HttpResponse:
    """Download the agreement figures as JSON."""
    study = get_object_or_404(Study, slug=slug)
    content = json.dumps(exports.agreement_document(study=study), indent=2, default=float)
    return _download(content, f"{study.slug}-agreement.json", "application/json")
