"""The planner's rating comparison: a pilot's means and spread to power per participants per cell."""

import pytest
from django.urls import reverse

from modeling.rating_plans import rating_pilot
from survey.services.continuations import rating_setup_update
from tests.modeling.test_rating_report import RATED, rate_everyone

pytestmark = pytest.mark.django_db

PLAN = {
    "grid": "2, 12, 40",
    "sd": "1.2",
    "cell_sd": "0.3",
    "a": "rfs_tree",
    "b": "rfs_indefinite",
    "replicates": "30",
    "power": "0.8",
    "seed": "0",
    "mean_rfs_tree": "3.5",
    "mean_rfs_indefinite": "5",
    "mean_human": "5",
}


def url(study) -> str:
    return reverse("modeling:rating_plan", args=[study.slug])


def test_the_plan_answers_how_many_participants_per_cell(demo_study, rclient):
    page = rclient.get(url(demo_study))
    assert page.status_code == 200
    assert "The study has no ratings yet" in page.content.decode()
    page = rclient.get(url(demo_study), PLAN)
    assert page.status_code == 200
    text = page.content.decode()
    assert 'id="rating-plan-answer"' in text
    assert "participants per cell" in text
    plan = page.context["plan"]
    assert plan.n_cells == 16
    powers = [p.power["rfs_tree vs rfs_indefinite"] for p in plan.points]
    assert powers[-1] > 0.9 > powers[0]
    assert plan.answer.startswith("About 12 participants per cell (192 in all)") or (
        plan.answer.startswith("About 40")
    )


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        ({"sd": "0"}, "Ensure this value is greater than or equal to 0.1."),
        ({"mean_human": "9"}, "Ensure this value is less than or equal to 7."),
        ({"grid": "12, 2"}, "Give the sizes in increasing order, without repeats."),
        ({"grid": "a, b"}, "Give whole numbers separated by commas"),
        ({"grid": "500"}, "Every size must be 1 to 200 participants per cell."),
        ({"b": "rfs_tree"}, "the pair must be two different sources of the pilot"),
    ],
)
def test_bad_plan_parameters_are_refused_with_their_message(demo_study, rclient, bad, message):
    page = rclient.get(url(demo_study), {**PLAN, **bad})
    assert page.status_code == 400
    assert message in page.content.decode()
    assert page.context["plan"] is None


def test_the_pilot_is_the_studys_ratings_so_far(finished_run):
    rate_everyone(finished_run.study)
    pilot = rating_pilot(study=finished_run.study)
    assert list(pilot["means"]) == list(RATED)
    assert pilot["means"]["rfs_tree"] == pytest.approx(3.5, abs=0.1)
    assert pilot["means"]["rfs_indefinite"] == pytest.approx(5.5, abs=0.1)
    assert pilot["sd"] == pytest.approx(0.5, abs=0.05)
    assert pilot["from_ratings"]


def test_without_ratings_the_pilot_is_every_source_alike(demo_study):
    rating_setup_update(study=demo_study, items="both", sources=["rfs_gh", "human"])
    assert rating_pilot(study=demo_study) == {
        "means": {"rfs_gh": 4.0, "human": 4.0},
        "sd": 1.5,
        "n_cells": 16,
        "from_ratings": False,
    }
