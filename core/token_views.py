"""The researchers' API-token page: their own key and the robot accounts' keys."""

from django import forms
from django.contrib import messages
from django.contrib.auth.validators import UnicodeUsernameValidator
from django.core.exceptions import ValidationError
from django.http import Http404, HttpRequest, HttpResponse
from django.shortcuts import redirect, render
from django.views.decorators.cache import never_cache
from django.views.decorators.http import require_POST

from core import tokens
from core.roles import researcher_required


class RobotForm(forms.Form):
    name = forms.CharField(
        max_length=150,
        validators=[UnicodeUsernameValidator()],
        help_text="The robot's account name: letters, digits and @/./+/-/_ only.",
    )


def _page(
    request: HttpRequest, *, form: RobotForm | None = None, new_key=None, status: int = 200
) -> HttpResponse:
    """Render the token page, with a key just made (shown in this one answer only)."""
    context = {
        "holders": tokens.token_holders_for(researcher=request.user),
        "others": tokens.others_tokens_for(researcher=request.user),
        "form": form or RobotForm(),
        "new_key": new_key,
    }
    return render(request, "studies/tokens.html", context, status=status)


def _or_404(user):
    if user is None:  # another person's account: its token is none of this page's business
        raise Http404("No such robot account.")
    return user


@never_cache
@researcher_required
def token_list(request: HttpRequest) -> HttpResponse:
    """List the researcher's own token and the robot accounts' tokens, by prefix only."""
    return _page(request)


@never_cache
@researcher_required
@require_POST
def robot_new(request: HttpRequest) -> HttpResponse:
    """Create a robot account with its token and show the key this once."""
    form = RobotForm(request.POST)
    if not form.is_valid():
        return _page(request, form=form, status=400)
    try:
        robot, key = tokens.robot_create(name=form.cleaned_data["name"])
    except ValidationError as error:
        form.add_error("name", error)
        return _page(request, form=form, status=400)
    return _page(request, new_key={"user": robot, "key": key})


@never_cache
@researcher_required
@require_POST
def token_new(request: HttpRequest, user_id: int) -> HttpResponse:
    """Give the researcher or a robot a new key (the old one stops working) and show it once."""
    user = _or_404(tokens.manageable_user(researcher=request.user, user_id=user_id))
    return _page(request, new_key={"user": user, "key": tokens.token_rotate(user=user)})


@never_cache
@researcher_required
@require_POST
def token_revoke(request: HttpRequest, user_id: int) -> HttpResponse:
    """Delete the key of the researcher or a robot (a superuser: anybody's)."""
    user = _or_404(tokens.revocable_user(researcher=request.user, user_id=user_id))
    if tokens.token_revoke(user=user):
        messages.success(request, f"The key of {user.get_username()} was revoked.")
    return redirect("tokens")
