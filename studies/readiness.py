"""Check whether a study's material is complete enough to launch."""

from collections.abc import Callable
from dataclasses import dataclass

from studies.models import Study

ERROR = "error"
WARNING = "warning"

# Checks that need survey or annotator knowledge are registered by those apps in ready().
_checks: list[Callable[[Study], list["Finding"]]] = []


@dataclass(frozen=True)
class Finding:
    """One line of the readiness list: its level, what is wrong and the URL where it is fixed."""

    level: str  # "error" blocks launching, "warning" does not
    message: str
    url: str = ""


def register_check(check: Callable[[Study], list[Finding]]) -> None:
    """Add check(study) -> findings to every readiness check."""
    if check not in _checks:
        _checks.append(check)


def study_readiness(*, study: Study) -> list[Finding]:
    """Return every finding of every check on study, errors first, then warnings."""
    findings = [finding for check in _checks for finding in check(study)]
    return sorted(findings, key=lambda f: f.level != ERROR)


def readiness_errors(*, study: Study) -> list[Finding]:
    """Return the findings that block launching study."""
    return [finding for finding in study_readiness(study=study) if finding.level == ERROR]
