"""Forms of the study builder's pages: a study's texts, duplicating it, a bundle upload."""

from django import forms

from studies.bundle_zip import MAX_ZIP_BYTES
from studies.bundles import MAX_MANIFEST_BYTES
from studies.models import Study
from studies.validators import RESERVED_STUDY_SLUGS, SLUG_RE, field_problems

TEXT_WIDGETS = {
    "description": forms.Textarea(attrs={"rows": 3}),
    "consent_text": forms.Textarea(attrs={"rows": 10, "data-markdown": "consent"}),
    "guidelines": forms.Textarea(attrs={"rows": 10, "data-markdown": "guidelines"}),
}
SLUG_HELP = "Lower-case letters, digits, '-' and '_'; part of every link to the study."


def _slug_problems(value: str) -> list[str]:
    if not SLUG_RE.fullmatch(value):
        return ["A slug may hold only a-z, 0-9 and single '-' or '_' between them."]
    if value in RESERVED_STUDY_SLUGS:
        return [f"{value!r} names a page of the study builder; choose another slug."]
    problems = field_problems(Study, "slug", value)
    if not problems and Study.objects.filter(slug=value).exists():
        problems.append(f"A study with slug {value!r} already exists.")
    return problems


class _FieldProblems:
    """Run field_problems on every model field of the form, so the database's limits show."""

    def clean(self):
        cleaned = super().clean()
        for name, value in cleaned.items():
            if name in ("slug",) or value is None:
                continue
            for problem in field_problems(Study, name, value):
                self.add_error(name, problem)
        return cleaned


class StudyNewForm(_FieldProblems, forms.Form):
    slug = forms.CharField(max_length=50, help_text=SLUG_HELP)
    title = forms.CharField(max_length=200)
    description = forms.CharField(required=False, widget=TEXT_WIDGETS["description"])
    consent_text = forms.CharField(
        required=False,
        widget=TEXT_WIDGETS["consent_text"],
        help_text="Markdown. Participants read it before they agree to take part.",
    )
    guidelines = forms.CharField(
        required=False,
        widget=TEXT_WIDGETS["guidelines"],
        help_text="Markdown. Annotators open it beside the monologues.",
    )

    def clean_slug(self) -> str:
        value = self.cleaned_data["slug"]
        for problem in _slug_problems(value):
            raise forms.ValidationError(problem)
        return value


class StudyTextsForm(StudyNewForm):
    """The texts of an existing study: everything of the new-study form but the slug."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        del self.fields["slug"]


class StudyDuplicateForm(forms.Form):
    slug = forms.CharField(max_length=50, help_text=SLUG_HELP)
    title = forms.CharField(max_length=200)

    def clean_slug(self) -> str:
        value = self.cleaned_data["slug"]
        for problem in _slug_problems(value):
            raise forms.ValidationError(problem)
        return value


class BundleUploadForm(forms.Form):
    bundle = forms.FileField(
        help_text=f"A .zip of the bundle folder (study.json and media/), at most "
        f"{MAX_ZIP_BYTES // 2**20} MB."
    )
    slug = forms.CharField(
        max_length=50,
        required=False,
        help_text="Import under this slug instead of the bundle's own (optional).",
    )

    def clean_slug(self) -> str | None:
        value = self.cleaned_data["slug"].strip()
        if not value:
            return None
        for problem in _slug_problems(value):
            raise forms.ValidationError(problem)
        return value

    def clean_bundle(self):
        upload = self.cleaned_data["bundle"]
        if upload.size > MAX_ZIP_BYTES:
            raise forms.ValidationError(
                f"The file is larger than {MAX_ZIP_BYTES // 2**20} MB; nothing was imported."
            )
        return upload


class MarkdownPreviewForm(forms.Form):
    text = forms.CharField(required=False, max_length=MAX_MANIFEST_BYTES, strip=False)


class PeopleChangeForm(forms.Form):
    """One change on a study's people page; the membership services check what it asks for."""

    ACTIONS = [
        ("add", "Add"),
        ("role", "Change role"),
        ("remove", "Remove"),
        ("hand", "Hand ownership"),
        ("claim", "Claim"),
    ]
    action = forms.ChoiceField(choices=ACTIONS)
    username = forms.CharField(max_length=150, required=False)
    role = forms.CharField(max_length=20, required=False)

    def clean(self):
        cleaned = super().clean()
        if cleaned.get("action") not in (None, "claim") and not cleaned.get("username"):
            self.add_error("username", "Give the researcher's username.")
        return cleaned
