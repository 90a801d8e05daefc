"""The builder's page for probe points: where a monologue's prefixes may end (protocol 3, step 21)."""

from django.http import HttpRequest, HttpResponse
from django.shortcuts import get_object_or_404, render
from django.views.decorators.http import require_http_methods

from studies import probe_points as services
from studies.access import study_required
from studies.builder.monologue_views import _BadRequest, _run, _utterance
from studies.models import Study
from studies.prefixes import step_end_seconds
from studies.steps import monologue_steps, study_steps, word_ends


def _offset(request: HttpRequest) -> int:
    try:
        return int(request.POST.get("offset", ""))
    except ValueError:
        raise _BadRequest("offset must be a whole number") from None


def _steps_now(monologue) -> list[dict]:
    """Return the monologue's steps as the page lists them, for a script to redraw the list."""
    return [
        {"words": s.words, "utterance": s.utterance, "seconds": step_end_seconds(monologue, s)}
        for s in monologue_steps(monologue=monologue)
    ]


def _probe_add(study, request, user):
    utterance = _utterance(study, request)
    services.probe_point_add(utterance=utterance, offset=_offset(request), user=user)
    steps = _steps_now(utterance.monologue)
    return {"steps": steps}, (
        f"Probe point placed in utterance {utterance.order}: {len(steps)} steps."
    )


def _probe_remove(study, request, user):
    utterance = _utterance(study, request)
    services.probe_point_remove(utterance=utterance, offset=_offset(request), user=user)
    steps = _steps_now(utterance.monologue)
    return {"steps": steps}, (
        f"Probe point removed from utterance {utterance.order}: {len(steps)} steps."
    )


_ACTIONS = {"probe-add": _probe_add, "probe-remove": _probe_remove}


def probe_rows(study: Study) -> list[dict]:
    """Return per monologue its utterances as words with the gaps after them, and its steps."""
    steps = study_steps(study=study)
    rows = []
    for monologue in study.monologues.order_by("order").select_related("recording"):
        own = steps[monologue.slug]
        cuts = {(s.utterance_id, s.end): s for s in own if not s.ends_utterance}
        utterances = []
        for utterance in monologue.utterances.order_by("order"):
            ends = word_ends(utterance.text)
            start, words = 0, []
            for number, end in enumerate(ends, start=1):
                step = cuts.get((utterance.id, end))
                words.append(
                    {
                        "text": utterance.text[start:end].strip(),
                        "offset": end,
                        "last": number == len(ends),
                        "step": step.number if step else None,
                    }
                )
                start = end
            utterances.append({"utterance": utterance, "words": words})
        rows.append(
            {
                "monologue": monologue,
                "utterances": utterances,
                "steps": [{"step": s, "seconds": step_end_seconds(monologue, s)} for s in own],
                "inner": len(cuts),
            }
        )
    return rows


@study_required
@require_http_methods(["GET", "POST"])
def probe_points(request: HttpRequest, slug: str) -> HttpResponse:
    """Show each monologue's transcript with a probe point to place or remove after every word."""
    study = get_object_or_404(Study, slug=slug)
    if request.method == "POST":
        if "probe" in request.POST:
            # A gap's own button without the script: "add:27" or "remove:27".
            posted = request.POST.copy()
            verb, _, offset = posted["probe"].partition(":")
            posted["action"], posted["offset"] = f"probe-{verb}", offset
            request.POST = posted
        return _run(request, study, _ACTIONS, "study-probe-points")
    return render(request, "studies/probe_points.html", {"study": study, "rows": probe_rows(study)})
