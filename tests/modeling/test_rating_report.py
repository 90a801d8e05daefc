"""The report's section on the naturalness ratings, from the survey's valid ratings."""

import pytest
from django.urls import reverse
from django.utils import timezone

from modeling.rating_report import rating_section, rating_verdict
from survey.models import Participant, Rating, State
from survey.services.continuations import rating_setup_update

pytestmark = pytest.mark.django_db

# A pilot in which the indefinite is rated 2 points more natural than the tree in every cell.
RATED = {"rfs_tree": 3, "rfs_indefinite": 5}


def rate_everyone(study) -> int:
    """Give each valid participant of study a rating of a source, alternating within cells."""
    rating_setup_update(study=study, items="both", sources=list(RATED))
    people = Participant.objects.filter(
        study=study, state=State.COMPLETED, attention_passed=True
    ).order_by("cell_id", "pk")
    ratings = []
    for i, p in enumerate(people):
        source = list(RATED)[i % 2]
        ratings.append(
            Rating(
                participant=p,
                source=source,
                form="that_N" if source == "rfs_tree" else "a_N",
                target_slug="o1",
                sentence="Now take it.",
                value=RATED[source] + (i // 2) % 2,
                answered_at=timezone.now(),
            )
        )
    Rating.objects.bulk_create(ratings)
    return len(ratings)


def test_the_report_shows_each_sources_mean_and_the_paired_test(finished_run, rclient):
    study = finished_run.study
    n = rate_everyone(study)
    section = rating_section(study=study)
    analysis = section["analysis"]
    assert analysis.n_participants == n
    tree, indefinite = analysis.sources
    assert tree.mean < indefinite.mean
    (pair,) = analysis.pairs
    assert pair.mean_difference == pytest.approx(-2.0, abs=0.5)
    assert pair.p_holm < 0.05
    assert section["verdict"].startswith("rfs_indefinite was rated more natural than rfs_tree")
    page = rclient.get(reverse("modeling:report", args=[study.slug, finished_run.pk]))
    text = page.content.decode()
    assert 'id="ratings"' in text
    assert 'data-source="rfs_indefinite"' in text
    assert "rfs_indefinite was rated more natural than rfs_tree" in text


def test_a_study_without_the_rating_item_has_no_section(finished_run, rclient):
    assert rating_section(study=finished_run.study) is None
    page = rclient.get(reverse("modeling:report", args=[finished_run.study.slug, finished_run.pk]))
    assert 'id="ratings"' not in page.content.decode()


def test_the_verdict_says_when_no_source_beats_another(demo_study):
    rating_setup_update(study=demo_study, items="both", sources=list(RATED))
    analysis = rating_section(study=demo_study)["analysis"]
    assert rating_verdict(analysis) == (
        "No two sources were rated in the same cells yet: nothing to compare."
    )


def test_the_verdict_says_when_no_pair_differs():
    import pandas as pd

    from modeling.engine.ratings import analyse_ratings

    rows = [
        {"participant": f"P{i}", "monologue": "m1", "prefix": k, "object": "o", "form": "it"}
        | {"model": model, "rating": 4 + (k + j) % 2}
        for i, (k, j, model) in enumerate(
            (k, j, model) for k in range(1, 9) for j, model in enumerate(("a", "b"))
        )
    ]
    verdict = rating_verdict(analyse_ratings(pd.DataFrame(rows), models=["a", "b"]))
    assert verdict == (
        "No source was rated more natural than another (Wilcoxon signed-rank over cells, "
        "Holm-adjusted p > 0.05 for the one pair)."
    )
