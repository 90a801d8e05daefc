"""Template context shared by every page: the user's roles."""

from django.http import HttpRequest

from core.roles import is_annotator, is_researcher


def roles(request: HttpRequest) -> dict[str, bool]:
    """Tell templates whether the user is a researcher or an annotator."""
    user = getattr(request, "user", None)
    if user is None:
        return {"is_researcher": False, "is_annotator": False}
    return {"is_researcher": is_researcher(user), "is_annotator": is_annotator(user)}
