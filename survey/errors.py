"""Refusals of the listening survey: what a participant's post or a researcher's file is told."""

from typing import Any

from modeling.engine.problems import Problems


class EntryError(ValueError):
    """A participant link whose parameters are incomplete or malformed."""


class StepError(Exception):
    """A participant's post that does not fit their current step; nothing was changed."""

    def __init__(self, message: str, *, current: bool = False):
        super().__init__(message)
        self.message = message
        self.current = current


class Withdrawn(StepError):
    """A post of a participation that was withdrawn and erased meanwhile; nothing was stored."""

    def __init__(self) -> None:
        super().__init__("This participation was withdrawn: its data is erased.")


class Refused(Exception):
    """An entry that is turned away politely (for example a repeat worker)."""

    def __init__(self, message: str):
        super().__init__(message)
        self.message = message


class NotOpen(Exception):
    """An entry into a study that is not live (a draft, or closed); status says which."""

    def __init__(self, status: str):
        super().__init__(f"The study is {status}.")
        self.status = status


class ImportProblems(Problems):
    """Rows that cannot be imported; ``problems`` holds one line per fault."""


def shown(value: Any) -> str:
    """Return a value sent by a client or a file as a refusal quotes it: repr, cut short."""
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


class RatingProblems(Problems):
    """A rating item's set-up that cannot be stored; ``problems`` holds one line per fault."""
