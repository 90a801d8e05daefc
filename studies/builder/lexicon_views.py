"""The builder's lexicon page: pronunciations for the words the aligner's dictionary lacks."""

from django.contrib import messages
from django.http import HttpRequest, HttpResponse
from django.shortcuts import get_object_or_404, redirect, render
from django.views.decorators.http import require_http_methods

from studies import lexicon as services
from studies.access import study_required
from studies.alignment import monologue_lexicon, monologue_unknown_words
from studies.models import LexiconEntry, Study
from studies.pronunciations import EXAMPLE, PHONES, PronunciationError, pronunciation_suggest


def _post(request: HttpRequest, study: Study) -> HttpResponse:
    action = request.POST.get("action", "")
    try:
        if action == "entry-set":
            entry = services.lexicon_entry_set(
                study=study,
                word=request.POST.get("word", ""),
                pronunciation=request.POST.get("pronunciation", ""),
                user=request.user,
            )
            messages.success(request, f"Saved: {entry.word} is said {entry.pronunciation}.")
        elif action == "entry-delete":
            entry = get_object_or_404(LexiconEntry, study=study, pk=request.POST.get("entry") or 0)
            services.lexicon_entry_delete(entry=entry, user=request.user)
            messages.success(request, f"Removed the pronunciation of {entry.word}.")
        else:
            return HttpResponse("unknown action", status=400, content_type="text/plain")
    except (services.LexiconRefused, PronunciationError) as error:
        messages.error(request, str(error))
    return redirect("study-lexicon", study.slug)


@study_required
@require_http_methods(["GET", "POST"])
def lexicon(request: HttpRequest, slug: str) -> HttpResponse:
    """List the words nothing pronounces, with suggestions, and the study's own pronunciations."""
    study = get_object_or_404(Study, slug=slug)
    if request.method == "POST":
        return _post(request, study)
    known = monologue_lexicon(study)
    missing = []
    for monologue in study.monologues.order_by("order"):
        for word in monologue_unknown_words(monologue, known):
            if word not in (m["word"] for m in missing):
                missing.append({"word": word, "suggestion": pronunciation_suggest(word)})
    return render(
        request,
        "studies/lexicon.html",
        {
            "study": study,
            "missing": missing,
            "entries": list(LexiconEntry.objects.filter(study=study)),
            "example": EXAMPLE,
            "phones": " ".join(sorted(PHONES)),
        },
    )
