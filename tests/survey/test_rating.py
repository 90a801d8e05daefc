"""The rating item: its set-up, the forms per source, the participant's step, balance, exports."""

import csv
import io
import json

import pytest
from django.urls import reverse

from studies.readiness import study_readiness
from survey import exports
from survey.errors import RatingProblems
from survey.models import (
    Continuation,
    Participant,
    Rating,
    SourceForm,
    State,
    SurveyItems,
    SurveySettings,
)
from survey.rating_selectors import rating_cells, rating_counts
from survey.services.continuations import (
    continuation_set,
    rating_setup_update,
    source_forms_replace,
)
from tests.survey.factories import Walker
from tests.survey.rating_fixtures import TEMPLATE, rating_set_up, run_choices

pytestmark = pytest.mark.django_db


def continuation(study, **overrides):
    fields = {
        "study": study,
        "monologue": "m1",
        "prefix": 2,
        "target": "tube-1",
        "noun": "tube",
        "template": TEMPLATE,
        **overrides,
    }
    return continuation_set(**fields)


def refused(call, **fields) -> str:
    with pytest.raises(RatingProblems) as caught:
        call(**fields)
    return "\n".join(caught.value.problems)


def test_a_continuation_is_stored_per_cell_and_replaced(demo_study):
    continuation(demo_study)
    continuation(demo_study, template="Then {form} goes in the box.", target="box", noun="box")
    stored = Continuation.objects.get(study=demo_study)
    assert (stored.monologue.slug, stored.prefix, stored.target.slug) == ("m1", 2, "box")
    assert stored.template == "Then {form} goes in the box."


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"template": "Now put it in the holder."}, "exactly once"),
        ({"template": "Put {form} next to {form}."}, "(it holds it 2 times)"),
        ({"template": "Put {form} in {the} holder."}, "Only {form} may stand in braces"),
        ({"template": "{form}"}, "needs words around the form"),
        ({"template": "Put {form} " + "x" * 200}, "at most 200 characters"),
        ({"target": "unicorn"}, "must be one of the study's objects"),
        ({"prefix": 5}, "between 1 and 4"),
        ({"prefix": 0}, "between 1 and 4"),
        ({"monologue": "m9"}, "Unknown monologue."),
        ({"noun": "  "}, "Give the object's name"),
        ({"noun": "t" * 51}, "at most 50 characters"),
    ],
)
def test_a_bad_continuation_is_refused_with_its_message_and_nothing_is_stored(
    demo_study, overrides, message
):
    assert message in refused(
        continuation,
        study=demo_study,
        **{
            "monologue": "m1",
            "prefix": 2,
            "target": "tube-1",
            "noun": "tube",
            "template": TEMPLATE,
            **overrides,
        },
    )
    assert not Continuation.objects.exists()


def test_the_set_up_needs_two_sources_for_a_rating_and_known_ones(demo_study):
    assert "at least two form sources" in refused(
        rating_setup_update, study=demo_study, items=SurveyItems.RATING, sources=["rfs_tree"]
    )
    assert "Unknown form source: 'gpt'" in refused(
        rating_setup_update, study=demo_study, items=SurveyItems.BOTH, sources=["rfs_tree", "gpt"]
    )
    assert "Choose what participants answer" in refused(
        rating_setup_update, study=demo_study, items="essay", sources=[]
    )
    assert not SurveySettings.objects.filter(study=demo_study).exclude(items="status").exists()
    settings = rating_setup_update(
        study=demo_study, items=SurveyItems.BOTH, sources=["human", "rfs_tree"]
    )
    # Kept in the sources' fixed order, whatever order they were ticked in.
    assert settings.rating_sources == ["rfs_tree", "human"]


def test_forms_are_stored_per_cell_object_and_source_and_a_missing_human_form_is_skipped(
    demo_study,
):
    rating_set_up(demo_study, human_missing={("m1", 2)})
    n_cells, n_objects = 16, demo_study.scene_objects.count()
    assert (
        SourceForm.objects.filter(study=demo_study).count() == n_cells * n_objects * 5 - n_objects
    )
    rows = {(r["monologue"].slug, r["prefix"]): r for r in rating_cells(study=demo_study)}
    assert len(rows) == n_cells
    skipped = rows[("m1", 2)]
    assert skipped["available"] == ["rfs_tree", "rfs_indefinite"]
    assert [(o.source, o.sentence) for o in skipped["offers"]] == [
        ("rfs_tree", "Now put that tube in the holder."),
        ("rfs_indefinite", "Now put a tube in the holder."),
        ("human", ""),
    ]
    assert rows[("m1", 3)]["available"] == ["rfs_tree", "rfs_indefinite", "human"]


def test_forms_with_no_words_are_skipped_and_taking_forms_again_replaces_them(demo_study):
    rating_set_up(demo_study)
    choices = run_choices(demo_study, forms={"rfs_tree": "other", "rfs_gh": "that"})
    assert source_forms_replace(study=demo_study, choices=choices, taken_from="model run 2") == (
        len(choices)
    )
    assert set(SourceForm.objects.values_list("source", "form", "taken_from")) == {
        ("rfs_gh", "that", "model run 2")
    }


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        ({"monologue": "m9"}, "choice 1: unknown monologue 'm9'."),
        ({"prefix": 9}, "choice 1: m1 has no prefix 9."),
        ({"prefix": "1"}, "choice 1: the prefix must be a whole number from 1."),
        ({"object": "moon"}, "choice 1: unknown object 'moon'."),
        ({"forms": {"rfs_tree": "those"}}, "choice 1: rfs_tree chose an unknown form 'those'."),
        ({"forms": []}, "choice 1: forms must be an object."),
    ],
)
def test_bad_choices_are_refused_and_the_forms_taken_before_stay(demo_study, bad, message):
    rating_set_up(demo_study)
    before = SourceForm.objects.count()
    choices = run_choices(demo_study)
    choices[0] = {**choices[0], **bad}
    assert message in refused(
        source_forms_replace, study=demo_study, choices=choices, taken_from="model run 2"
    )
    assert SourceForm.objects.count() == before
    assert not SourceForm.objects.filter(taken_from="model run 2").exists()


def walk_to_rating(study, *, items=SurveyItems.BOTH) -> Walker:
    walker = Walker(study)
    assert walker.consent().status_code == 302
    assert walker.memorise().status_code == 302
    assert walker.listen().status_code == 302
    if items == SurveyItems.BOTH:
        walker.answer_both()
    assert walker.refresh().state == State.RATING
    return walker


def test_with_both_the_participant_rates_after_the_two_questions(demo_study):
    rating_set_up(demo_study)
    walker = walk_to_rating(demo_study)
    page = walker.client.get(walker.url("rate"))
    assert page.status_code == 200
    text = page.content.decode()
    source = walker.participant.rating_source
    words = {"rfs_tree": "that tube", "rfs_indefinite": "a tube", "human": "this tube"}[source]
    assert f"Now put {words} in the holder." in text
    assert "Very unnatural" in text and "Very natural" in text
    # Consent, scene, listen, Q1, Q2, the rating, which scene, about you, done.
    assert "Step 6 of 9" in text
    response = walker.client.post(walker.url("rate"), {"value": "6"})
    assert response["Location"] == walker.url("attention")
    rating = Rating.objects.get(participant=walker.participant)
    assert (rating.value, rating.source, rating.target_slug) == (6, source, "tube-1")
    assert rating.sentence == f"Now put {words} in the holder."
    assert walker.refresh().state == State.ATTENTION
    assert walker.participant.answers.count() == 2


def test_rating_alone_follows_the_listening_step(demo_study):
    rating_set_up(demo_study, items=SurveyItems.RATING)
    walker = walk_to_rating(demo_study, items=SurveyItems.RATING)
    page = walker.client.get(walker.url("rate")).content.decode()
    assert "Step 4 of 7" in page
    walker.client.post(walker.url("rate"), {"value": "1"})
    assert walker.attention().status_code == 302
    assert walker.demographics().status_code == 302
    assert walker.refresh().state == State.COMPLETED
    assert not walker.participant.answers.exists()
    # Nothing to say about cognitive status: the rating-only participant is no response.
    assert exports.write(kind="responses", study=demo_study, stream=io.StringIO()) == 0


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("0", "The rating must be between 1 and 7."),
        ("8", "The rating must be between 1 and 7."),
        ("natural", "Choose a rating from 1 to 7."),
        ("", "Choose a rating from 1 to 7."),
    ],
)
def test_a_bad_rating_is_refused_with_its_message_and_nothing_changes(demo_study, value, message):
    rating_set_up(demo_study)
    walker = walk_to_rating(demo_study)
    response = walker.client.post(walker.url("rate"), {"value": value})
    assert response.status_code == 400
    assert message in response.content.decode()
    assert not Rating.objects.exists()
    assert walker.refresh().state == State.RATING


def test_a_second_post_back_or_refresh_changes_nothing(demo_study):
    rating_set_up(demo_study)
    walker = walk_to_rating(demo_study)
    assert walker.client.post(walker.url("rate"), {"value": "5"}).status_code == 302
    again = walker.client.post(walker.url("rate"), {"value": "2"})
    assert again.status_code == 400
    assert "already answered" in again.content.decode()
    assert list(Rating.objects.values_list("value", flat=True)) == [5]
    # Back to the rating page: the participant is led to their current step.
    assert walker.client.get(walker.url("rate"))["Location"] == walker.url("attention")


def test_each_cell_shows_every_source_to_as_many_participants(demo_study):
    rating_set_up(demo_study, human_missing={("m2", 1)})
    for _ in range(48):
        assert Walker(demo_study).consent().status_code == 302
    per_cell: dict[tuple, list[str]] = {}
    for p in Participant.objects.select_related("cell__monologue"):
        per_cell.setdefault((p.cell.monologue.slug, p.cell.prefix), []).append(p.rating_source)
    assert len(per_cell) == 16
    for key, sources in per_cell.items():
        if key == ("m2", 1):
            # The speaker did not refer to the object here: only the two models are shown.
            assert sorted(sources).count("rfs_tree") in (1, 2)
            assert set(sources) == {"rfs_tree", "rfs_indefinite"}
        else:
            # Three participants, three sources: one each (live reservations count).
            assert sorted(sources) == ["human", "rfs_indefinite", "rfs_tree"]


def test_an_expired_reservation_frees_its_source(demo_study):
    rating_set_up(demo_study, sources=("rfs_tree", "human"))
    # Two in every one of the 16 cells, one per source: no tie is left for the seed to break.
    for _ in range(32):
        Walker(demo_study).consent()
    first = Participant.objects.order_by("pk").first()
    in_its_cell = Participant.objects.filter(cell_id=first.cell_id)
    assert sorted(in_its_cell.values_list("rating_source", flat=True)) == ["human", "rfs_tree"]
    Participant.objects.filter(pk=first.pk).update(reserved_until=first.created_at)
    Walker(demo_study).consent()
    latest = Participant.objects.order_by("pk").last()
    # The cell whose reservation lapsed is the emptiest again, and so is the lapsed one's source.
    assert latest.cell_id == first.cell_id
    assert latest.rating_source == first.rating_source


def test_ratings_csv_and_the_dashboard_count_valid_participants_per_cell_and_source(
    demo_study, rclient
):
    rating_set_up(demo_study)
    walker = walk_to_rating(demo_study)
    walker.client.post(walker.url("rate"), {"value": "4"})
    walker.attention()
    walker.demographics()
    excluded = walk_to_rating(demo_study)
    excluded.client.post(excluded.url("rate"), {"value": "7"})
    excluded.attention(passed=False)
    excluded.demographics()
    stream = io.StringIO()
    assert exports.write(kind="ratings", study=demo_study, stream=stream) == 1
    rows = list(csv.DictReader(io.StringIO(stream.getvalue())))
    p = walker.refresh()
    assert rows == [
        {
            "participant": f"P{p.pk}",
            "monologue": p.cell.monologue.slug,
            "prefix": str(p.cell.prefix),
            "object": "tube-1",
            "model": p.rating_source,
            "form": {"rfs_tree": "that_N", "rfs_indefinite": "a_N", "human": "this_N"}[
                p.rating_source
            ],
            "rating": "4",
        }
    ]
    counts = rating_counts(study=demo_study)
    assert counts["sources"] == ["rfs_tree", "rfs_indefinite", "human"]
    cell = f"{p.cell.monologue.slug} prefix {p.cell.prefix}"
    row = next(r for r in counts["cells"] if r["cell"] == cell)
    assert sum(row["counts"]) == 1
    assert row["counts"][counts["sources"].index(p.rating_source)] == 1
    page = rclient.get(reverse("survey:dashboard", args=[demo_study.slug])).content.decode()
    assert "Ratings per cell and source" in page
    assert f'data-rating-cell="{cell}"' in page
    wide = io.StringIO()
    exports.write(kind="participants", study=demo_study, stream=wide)
    mine = next(
        r for r in csv.DictReader(io.StringIO(wide.getvalue())) if r["participant"] == f"P{p.pk}"
    )
    assert (mine["rating_source"], mine["rating"]) == (p.rating_source, "4")
    assert mine["rating_form"] == rows[0]["form"] and float(mine["rating_seconds"]) >= 0
    download = rclient.get(reverse("survey:export", args=[demo_study.slug, "ratings"]))
    assert download.status_code == 200
    assert download.content.decode().startswith("participant,monologue,prefix,object,model,form")


def test_readiness_asks_for_a_continuation_and_forms_in_every_cell(demo_study):
    rating_setup_update(study=demo_study, items=SurveyItems.BOTH, sources=["rfs_tree", "human"])
    demo_study.refresh_from_db()
    messages = [f.message for f in study_readiness(study=demo_study)]
    assert any("16 cells have no continuation to rate" in m for m in messages)
    continuation(demo_study, prefix=1)
    demo_study.refresh_from_db()
    messages = [f.message for f in study_readiness(study=demo_study)]
    assert any("15 cells have no continuation" in m for m in messages)
    assert any("1 cells have no form of a chosen source" in m for m in messages)
    rating_set_up(demo_study, sources=("rfs_tree", "human"))
    messages = [f.message for f in study_readiness(study=demo_study)]
    assert not any("continuation" in m or "form" in m for m in messages)


def test_the_rating_page_sets_up_the_item_and_says_what_is_wrong(demo_study, rclient):
    url = reverse("survey:rating", args=[demo_study.slug])
    assert rclient.get(url).status_code == 200
    bad = rclient.post(url, {"items": "both", "sources": ["rfs_tree"]})
    assert bad.status_code == 400
    assert "at least two form sources" in bad.content.decode()
    assert not SurveySettings.objects.filter(study=demo_study).exclude(items="status").exists()
    good = rclient.post(url, {"items": "both", "sources": ["rfs_tree", "human"]})
    assert good.status_code == 302
    save = reverse("survey:rating-continuation", args=[demo_study.slug])
    data = {"monologue": "m1", "prefix": "2", "target": "box", "noun": "box"}
    bad = rclient.post(save, {**data, "template": "Now open the box."})
    assert bad.status_code == 400
    assert "must hold {form} exactly once" in bad.content.decode()
    assert not Continuation.objects.exists()
    assert rclient.post(save, {**data, "template": "Now open {form}."}).status_code == 302
    page = rclient.get(url).content.decode()
    assert 'value="Now open {form}."' in page
    assert "no form here: skipped in this cell" in page


def test_a_participant_whose_form_was_taken_away_moves_on_without_a_rating(demo_study):
    rating_set_up(demo_study)
    walker = walk_to_rating(demo_study)
    SourceForm.objects.filter(source=walker.participant.rating_source).delete()
    refused = walker.client.post(walker.url("rate"), {"value": "3"})
    assert refused.status_code == 400
    assert "There is no continuation to rate here" in refused.content.decode()
    assert walker.client.get(walker.url("rate"))["Location"] == walker.url("attention")
    assert walker.refresh().state == State.ATTENTION
    assert not Rating.objects.exists()


def test_one_continuation_goes_to_every_cell_without_one_or_replaces_them(demo_study, rclient):
    continuation(demo_study, prefix=3, template="Then {form} goes in the box.")
    url = reverse("survey:rating-every-cell", args=[demo_study.slug])
    data = {"target": "tube-2", "noun": "tube", "template": "Now put {form} in the holder."}
    bad = rclient.post(url, {**data, "template": "Now {form} and {form}."})
    assert bad.status_code == 400
    assert "(it holds it 2 times)" in bad.content.decode()
    assert Continuation.objects.count() == 1
    assert rclient.post(url, data).status_code == 302
    assert Continuation.objects.count() == 16
    kept = Continuation.objects.get(monologue__slug="m1", prefix=3)
    assert kept.template == "Then {form} goes in the box."
    assert rclient.post(url, {**data, "replace": "on"}).status_code == 302
    assert set(Continuation.objects.values_list("template", "target__slug")) == {
        ("Now put {form} in the holder.", "tube-2")
    }


def post_events(walker, events):
    return walker.client.post(
        walker.url("events"), data=json.dumps({"events": events}), content_type="application/json"
    )


def test_the_point_chosen_is_logged_as_it_is_given_and_a_reload_shows_it(demo_study):
    rating_set_up(demo_study)
    walker = walk_to_rating(demo_study)
    assert (
        "checked"
        not in walker.client.get(walker.url("rate")).content.decode().split('name="value"')[3]
    )
    assert post_events(walker, [{"kind": "rate", "t": 10, "value": 2}]).status_code == 200
    assert post_events(walker, [{"kind": "rate", "t": 20, "value": 6}]).status_code == 200
    page = walker.client.get(walker.url("rate")).content.decode()
    assert 'value="6" required checked' in page
    assert 'value="2" required checked' not in page


@pytest.mark.parametrize(
    ("event", "message"),
    [
        ({"kind": "rate", "t": 1, "value": 8}, "a rate event's value must be a point from 1 to 7."),
        ({"kind": "rate", "t": 1, "value": 2.5}, "a rate event's value must be a point from 1"),
        ({"kind": "rate", "t": 1}, "a rate event needs value."),
        ({"kind": "select", "t": 1, "question": "q1", "object": "box"}, "is not expected"),
    ],
)
def test_a_bad_rating_event_is_refused_and_nothing_is_stored(demo_study, event, message):
    rating_set_up(demo_study)
    walker = walk_to_rating(demo_study)
    before = walker.participant.events.count()
    response = post_events(walker, [event])
    assert response.status_code == 400
    assert message in response.json()["error"]
    assert walker.participant.events.count() == before


def test_a_rating_event_is_refused_outside_the_rating_step(demo_study):
    rating_set_up(demo_study)
    walker = Walker(demo_study)
    walker.consent()
    walker.memorise()
    response = post_events(walker, [{"kind": "rate", "t": 1, "value": 3}])
    assert response.status_code == 400
    assert "is not expected at step listen" in response.json()["error"]
