"""The import page's forms: a linguistic.csv and responses.csv, checked as hostile uploads."""

import codecs

from django import forms
from django.conf import settings
from django.core.files import File

from modeling.services.data import LINGUISTIC_NAME, RESPONSES_NAME
from studies.builder.forms import StudyNewForm

CHUNK = 1024 * 1024
NEWLINE = b"\n"


def csv_upload_problem(upload: File, name: str) -> str | None:
    """Return why upload cannot be a CSV named name (too large, not UTF-8, a NUL), or None.

    The file is judged by its bytes alone, never by the name or type it was sent with.
    """
    limit = settings.ENGINE_UPLOAD_MAX_BYTES
    if upload.size > limit:
        return (
            f"{name}: the file is {upload.size:,} bytes; at most {limit:,} are accepted, "
            "nothing was imported."
        )
    decoder = codecs.getincrementaldecoder("utf-8")()
    line = 1
    upload.seek(0)
    try:
        for chunk in upload.chunks(CHUNK):
            nul = chunk.find(b"\x00")
            if nul >= 0:
                return f"{name}:{line + chunk.count(NEWLINE, 0, nul)}: a NUL byte; a CSV is text"
            decoder.decode(chunk)
            line += chunk.count(NEWLINE)
        decoder.decode(b"", final=True)
    except UnicodeDecodeError:
        # The reader's own words, so the page and import_engine_data say the same.
        return f"{name}:1: not UTF-8 text"
    finally:
        upload.seek(0)
    return None


class EngineDataUploadForm(forms.Form):
    linguistic = forms.FileField(
        label=LINGUISTIC_NAME,
        help_text="monologue,utterance,object,N,M,T: one row per monologue, utterance and object.",
    )
    responses = forms.FileField(
        label=RESPONSES_NAME,
        help_text="participant,monologue,prefix,q1,q2,attention_passed: one row per participant.",
    )

    def _clean_csv(self, field: str, name: str) -> File:
        upload = self.cleaned_data[field]
        problem = csv_upload_problem(upload, name)
        if problem:
            raise forms.ValidationError(problem)
        return upload

    def clean_linguistic(self) -> File:
        return self._clean_csv("linguistic", LINGUISTIC_NAME)

    def clean_responses(self) -> File:
        return self._clean_csv("responses", RESPONSES_NAME)


class EngineDataNewStudyForm(EngineDataUploadForm):
    """The two files and the slug of the study they make."""

    slug = StudyNewForm.base_fields["slug"]
    clean_slug = StudyNewForm.clean_slug
    field_order = ["slug", "linguistic", "responses"]
