"""Pages of the staff side shared by every app: the home page."""

from django.contrib.auth.decorators import login_required
from django.http import HttpRequest, HttpResponse
from django.shortcuts import render

from studies.selectors import study_list


@login_required
def home(request: HttpRequest) -> HttpResponse:
    """List the studies with links to each app's pages for them."""
    return render(request, "studies/home.html", {"studies": study_list()})
