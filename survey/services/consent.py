"""Writes of the consent texts participants agree to: each wording kept once, numbered."""

import hashlib

from django.db import IntegrityError, transaction
from django.db.models import Max

from studies.models import Study
from survey.errors import StepError
from survey.models import ConsentVersion

# Two first agreements to a new wording at once both try its number: the loser reads the row.
CREATE_ATTEMPTS = 3


class ConsentChanged(StepError):
    """The consent text changed after the participant's page showed it: nothing was agreed to."""

    def __init__(self) -> None:
        super().__init__(
            "The information about this study changed while you were reading it. "
            "Please read it again below and choose."
        )


def consent_sha256(text: str) -> str:
    """Return the hex SHA-256 of a consent text as its participants read it (UTF-8)."""
    return hashlib.sha256(text.encode()).hexdigest()


def consent_version_current(*, study: Study) -> ConsentVersion:
    """Return the version of the study's consent text as it reads now, numbering a new wording."""
    text = study.consent_text
    sha256 = consent_sha256(text)
    # Every consent but a new wording's first finds its version: one read, no transaction.
    found = ConsentVersion.objects.filter(study=study, sha256=sha256).order_by().first()
    if found is not None:
        return found
    return _consent_version_create(study=study, text=text, sha256=sha256)


@transaction.atomic
def _consent_version_create(*, study: Study, text: str, sha256: str) -> ConsentVersion:
    """Number a new wording of the consent text, or return the version a racing consent made."""
    for _ in range(CREATE_ATTEMPTS):
        found = ConsentVersion.objects.filter(study=study, sha256=sha256).first()
        if found is not None:
            return found
        latest = ConsentVersion.objects.filter(study=study).aggregate(n=Max("version"))["n"]
        try:
            with transaction.atomic():
                return ConsentVersion.objects.create(
                    study=study, version=(latest or 0) + 1, text=text, sha256=sha256
                )
        except IntegrityError:
            continue
    raise RuntimeError(f"The consent text of {study.slug} could not be numbered; try again.")
