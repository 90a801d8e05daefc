"""The researcher's pages for importing cue tiers: the upload per monologue, then its mapping."""

from django import forms
from django.contrib import messages
from django.core.exceptions import ValidationError
from django.http import HttpRequest, HttpResponse
from django.shortcuts import get_object_or_404, redirect, render
from django.views.decorators.http import require_POST

from annotator import cue_imports as services
from annotator.models import CueImportDraft, CueSource
from studies.access import study_required
from studies.models import Monologue, Study
from studies.timing_files import MAX_TIMING_BYTES

IGNORE = "ignore"


class CueUploadForm(forms.Form):
    monologue = forms.IntegerField(min_value=1, max_value=2**31 - 1)
    file = forms.FileField(label="ELAN .eaf or Praat .TextGrid file")

    def clean_file(self):
        upload = self.cleaned_data["file"]
        if upload.size > MAX_TIMING_BYTES:
            raise ValidationError(f"The file is larger than {MAX_TIMING_BYTES // 2**20} MB.")
        return upload


class CueMappingForm(forms.Form):
    """A kind (or ignore) per tier and an object (or ignore) per value, as the plan asks."""

    def __init__(self, *args, plan: services.ImportPlan, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.plan = plan
        kinds = [(str(k.id), f"{k.name} (counts as {k.counts_as})") for k in plan.kinds]
        objects = [(str(o.id), o.label) for o in plan.objects]
        for tier in plan.tiers:
            choices = [("", "— choose —"), (IGNORE, "ignore")]
            if tier.mappable:
                choices += kinds
            self.fields[f"tier-{tier.index}"] = forms.ChoiceField(
                choices=choices,
                required=False,
                label=tier.name,
                initial=str(tier.suggested_kind) if tier.suggested_kind else "",
            )
            if not tier.mappable:
                self.fields[f"tier-{tier.index}"].initial = IGNORE
        for value in plan.values:
            self.fields[f"value-{value.index}"] = forms.ChoiceField(
                choices=[("", "— choose —"), (IGNORE, "ignore"), *objects],
                required=False,
                label=value.value,
                initial=str(value.suggested_object) if value.suggested_object else "",
            )

    def mapping(self) -> tuple[dict[str, int | None], dict[str, int | None]]:
        """Return the chosen kind per tier and object per value; unchosen ones are left out."""

        def chosen(raw: str) -> int | None:
            return None if raw == IGNORE else int(raw)

        tiers = {
            tier.name: chosen(self.cleaned_data[f"tier-{tier.index}"])
            for tier in self.plan.tiers
            if self.cleaned_data.get(f"tier-{tier.index}")
        }
        values = {
            value.value: chosen(self.cleaned_data[f"value-{value.index}"])
            for value in self.plan.values
            if self.cleaned_data.get(f"value-{value.index}")
        }
        return tiers, values

    def rows(self) -> tuple[list[dict], list[dict]]:
        """Return the tiers and the values, each with its bound field, for the template."""
        tiers = [{"plan": t, "field": self[f"tier-{t.index}"]} for t in self.plan.tiers]
        values = [{"plan": v, "field": self[f"value-{v.index}"]} for v in self.plan.values]
        return tiers, values


def _sources(study: Study) -> dict[int, list[CueSource]]:
    found: dict[int, list[CueSource]] = {}
    rows = (
        CueSource.objects.filter(monologue__study=study, annotator__isnull=True)
        .select_related("imported_by")
        .order_by("imported_name", "id")
    )
    for source in rows:
        source.n_cues = source.cues.count()
        found.setdefault(source.monologue_id, []).append(source)
    return found


def _imports_page(request: HttpRequest, study: Study, *, form=None, status: int = 200):
    monologues = list(study.monologues.order_by("order").select_related("recording"))
    sources = _sources(study)
    rows = [
        {
            "monologue": m,
            "has_recording": getattr(m, "recording", None) is not None,
            "sources": sources.get(m.id, []),
        }
        for m in monologues
    ]
    return render(
        request,
        "annotator/cue_imports.html",
        {"study": study, "rows": rows, "form": form, "max_mb": MAX_TIMING_BYTES // 2**20},
        status=status,
    )


@study_required
def cue_imports(request: HttpRequest, slug: str) -> HttpResponse:
    """List each monologue's imported cue sources and take a new file of cue tiers."""
    study = get_object_or_404(Study, slug=slug)
    if request.method != "POST":
        return _imports_page(request, study)
    form = CueUploadForm(request.POST, request.FILES)
    if not form.is_valid():
        return _imports_page(request, study, form=form, status=400)
    monologue = Monologue.objects.filter(study=study, pk=form.cleaned_data["monologue"]).first()
    if monologue is None:
        form.add_error("monologue", "Choose a monologue of this study.")
        return _imports_page(request, study, form=form, status=400)
    upload = form.cleaned_data["file"]
    try:
        draft = services.cue_import_upload(
            monologue=monologue, user=request.user, file_name=upload.name, data=upload.read()
        )
    except ValidationError as error:
        form.add_error(None, error)
        return _imports_page(request, study, form=form, status=400)
    return redirect("annotator:cue-import-map", study.slug, draft.pk)


@study_required
def cue_import_map(request: HttpRequest, slug: str, pk: int) -> HttpResponse:
    """Map a kept upload's tiers to cue kinds and its values to objects; import on confirm."""
    study = get_object_or_404(Study, slug=slug)
    # Each researcher maps only their own uploads.
    draft = get_object_or_404(
        CueImportDraft.objects.select_related("monologue__study"),
        pk=pk,
        monologue__study=study,
        uploaded_by=request.user,
    )
    if request.method == "POST" and "discard" in request.POST:
        services.cue_import_discard(draft=draft)
        messages.info(request, f"{draft.file_name} discarded; nothing was imported.")
        return redirect("annotator:cue-imports", study.slug)
    try:
        plan = services.cue_import_plan(draft=draft)
    except ValidationError as error:
        services.cue_import_discard(draft=draft)
        messages.error(request, " ".join(error.messages))
        return redirect("annotator:cue-imports", study.slug)
    form = CueMappingForm(request.POST if request.method == "POST" else None, plan=plan)
    status = 200
    if request.method == "POST":
        if form.is_valid():
            tiers, values = form.mapping()
            try:
                result = services.cue_import_confirm(
                    draft=draft, tier_kinds=tiers, value_objects=values, user=request.user
                )
            except ValidationError as error:
                for message in error.messages:
                    form.add_error(None, message)
            else:
                verb = "replaced" if result.replaced else "imported"
                messages.success(
                    request,
                    f"{draft.file_name} {verb} for {draft.monologue.title}: {result.n_cues} "
                    f"cue(s), {result.n_ignored} interval(s) ignored.",
                )
                return redirect("annotator:cue-imports", study.slug)
        status = 400
    tiers, values = form.rows()
    return render(
        request,
        "annotator/cue_import_map.html",
        {"study": study, "plan": plan, "form": form, "tiers": tiers, "values": values},
        status=status,
    )


@require_POST
@study_required
def cue_import_remove(request: HttpRequest, slug: str, pk: int) -> HttpResponse:
    """Remove an imported cue source and its cues."""
    study = get_object_or_404(Study, slug=slug)
    source = get_object_or_404(CueSource, pk=pk, monologue__study=study, annotator__isnull=True)
    services.cue_import_remove(source=source)
    messages.success(request, f"{source.imported_name} removed with its cues.")
    return redirect("annotator:cue-imports", study.slug)
