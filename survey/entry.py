"""The platform parameters with which a participant enters a study."""

from dataclasses import dataclass


@dataclass(frozen=True)
class Entry:
    """The platform parameters a participant arrived with."""

    platform: str
    worker_id: str = ""
    platform_study_id: str = ""
    platform_session_id: str = ""
    assignment_id: str = ""
    hit_id: str = ""
    turk_submit_to: str = ""
    is_test: bool = False
    # The SHA-256 of the consent text the page showed ("" when no consent page was shown).
    consent_sha256: str = ""
