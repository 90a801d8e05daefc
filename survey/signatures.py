"""The survey's signed values: participant tokens in URLs, cookies and withdrawal links, entries."""

from dataclasses import asdict

from django.core import signing

from studies.models import Study
from survey.entry import Entry
from survey.errors import EntryError
from survey.models import Participant

# Every signed value names its use and its study in the salt, so that a value made for one use
# or one study does not verify for another (a test-run entry of study A creates nothing in B).
ENTRY = "entry"
TEST_RUN = "test-run"
PARTICIPANT_URL = "participant-url"
PARTICIPANT_COOKIE = "participant-cookie"
WITHDRAWAL = "withdrawal"
SIGNED_MAX_AGE = 24 * 3600


def _salt(purpose: str, slug: str) -> str:
    """Return the salt of the signed values of one purpose for the study slug."""
    return f"survey.{purpose}:{slug}"


def test_run_value(study: Study) -> str:
    """Return the signed query value that marks a researcher's test run of study."""
    return signing.dumps(study.pk, salt=_salt(TEST_RUN, study.slug))


def test_run_check(value: str, *, study: Study) -> None:
    """Raise EntryError unless value is study's signed test-run value of the last day."""
    try:
        signed_pk = signing.loads(value, salt=_salt(TEST_RUN, study.slug), max_age=SIGNED_MAX_AGE)
    except signing.BadSignature as error:
        raise EntryError(
            "This test-run link is not valid for this study (or older than a day)."
        ) from error
    if signed_pk != study.pk:  # A study deleted and made again under the same slug.
        raise EntryError("This test-run link belongs to another study.")


def entry_sign(entry: Entry, token: str, *, study: Study) -> str:
    """Return the entry and the new participant's token signed for study's consent form."""
    data = {"study": study.pk, "entry": asdict(entry), "token": token}
    return signing.dumps(data, salt=_salt(ENTRY, study.slug))


def entry_unsign(value: str, *, study: Study) -> tuple[Entry, str]:
    """Return the entry and token of study's signed consent form value, or raise EntryError."""
    try:
        data = signing.loads(value, salt=_salt(ENTRY, study.slug), max_age=SIGNED_MAX_AGE)
        if data["study"] != study.pk:
            raise EntryError("This consent form belongs to another study.")
        return Entry(**data["entry"]), str(data["token"])
    except (signing.BadSignature, KeyError, TypeError) as error:
        raise EntryError(
            "The consent form has expired; please open the study link again."
        ) from error


def _token_sign(purpose: str, participant: Participant) -> str:
    return signing.Signer(salt=_salt(purpose, participant.study.slug)).sign(participant.token)


def _token_unsign(purpose: str, value: str, slug: str) -> str | None:
    try:
        return signing.Signer(salt=_salt(purpose, slug)).unsign(value)
    except signing.BadSignature:
        return None


def token_sign(participant: Participant) -> str:
    """Return the participant's token as it appears in the URLs of their steps."""
    return _token_sign(PARTICIPANT_URL, participant)


def token_unsign(value: str, *, slug: str) -> str | None:
    """Return the token of a step URL's value for the study slug, or None if it is not one."""
    return _token_unsign(PARTICIPANT_URL, value, slug)


def withdrawal_sign(participant: Participant) -> str:
    """Return the participant's token as their withdrawal link carries it (it never expires)."""
    return _token_sign(WITHDRAWAL, participant)


def withdrawal_unsign(value: str, *, slug: str) -> str | None:
    """Return the token of a withdrawal link's value for the study slug, or None."""
    return _token_unsign(WITHDRAWAL, value, slug)


def cookie_sign(participant: Participant) -> str:
    """Return the value of the cookie that brings the participant's browser back."""
    return _token_sign(PARTICIPANT_COOKIE, participant)


def cookie_unsign(value: str, *, slug: str) -> str | None:
    """Return the token of a participant cookie's value for the study slug, or None."""
    return _token_unsign(PARTICIPANT_COOKIE, value, slug)
