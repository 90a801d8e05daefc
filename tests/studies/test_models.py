"""The database refuses study material that must never exist."""

import pytest
from django.core.exceptions import ValidationError
from django.db import IntegrityError, transaction

from studies.models import SceneObject
from studies.validators import validate_colour, validate_polygon
from tests.factories import (
    MonologueFactory,
    SceneFactory,
    SceneObjectFactory,
    StudyFactory,
    UtteranceFactory,
)

pytestmark = pytest.mark.django_db


def assert_integrity_error(create) -> None:
    with pytest.raises(IntegrityError), transaction.atomic():
        create()


def test_object_slug_is_unique_within_a_study():
    first = SceneObjectFactory(slug="tube")
    assert_integrity_error(lambda: SceneObjectFactory(study=first.study, slug="tube"))
    SceneObjectFactory(slug="tube")  # another study may use the same slug


def test_object_order_is_unique_within_a_study():
    first = SceneObjectFactory(order=1)
    assert_integrity_error(lambda: SceneObjectFactory(study=first.study, order=1))


def test_monologue_slug_is_unique_within_a_study():
    first = MonologueFactory(slug="m1")
    assert_integrity_error(lambda: MonologueFactory(study=first.study, slug="m1"))


def test_utterance_order_is_unique_within_a_monologue():
    first = UtteranceFactory(order=1)
    assert_integrity_error(lambda: UtteranceFactory(monologue=first.monologue, order=1))


def test_utterance_order_starts_at_one():
    assert_integrity_error(lambda: UtteranceFactory(order=0))


def test_utterance_text_is_not_empty():
    assert_integrity_error(lambda: UtteranceFactory(text=""))


def test_scene_size_is_positive():
    assert_integrity_error(lambda: SceneFactory(width=0))


def test_study_slug_is_unique():
    StudyFactory(slug="same")
    assert_integrity_error(lambda: StudyFactory(slug="same"))


@pytest.mark.parametrize(
    ("polygon", "message"),
    [
        ([[0.1, 0.1], [0.2, 0.2]], "at least 3 points, it has 2"),
        ([[0.1, 0.1], [0.2, 0.2], [1.2, 0.5]], "point 3 [1.2, 0.5] lies outside the image"),
        ([[0.1, 0.1], [0.2, 0.2], [-0.1, 0.5]], "point 3 [-0.1, 0.5] lies outside the image"),
        ([[0.1, 0.1], [0.2], [0.3, 0.3]], "point 2 must be a pair of numbers"),
        ("0.1,0.1 0.2,0.2", "must be a list of [x, y] points"),
    ],
)
def test_bad_polygon_is_refused_with_a_clear_message(polygon, message):
    with pytest.raises(ValidationError, match=message.replace("[", r"\[").replace("]", r"\]")):
        validate_polygon(polygon)


def test_bad_polygon_fails_model_validation():
    scene_object = SceneObjectFactory.build(study=StudyFactory(), polygon=[[0, 0], [1, 1]])
    with pytest.raises(ValidationError) as error:
        scene_object.full_clean()
    assert "polygon" in error.value.message_dict
    assert not SceneObject.objects.exists()


def test_valid_polygon_passes_model_validation_and_is_stored():
    polygon = [[0, 0], [1, 0], [0.5, 1]]
    scene_object = SceneObjectFactory.build(study=StudyFactory(), polygon=polygon)
    scene_object.full_clean()
    scene_object.save()
    assert SceneObject.objects.get(pk=scene_object.pk).polygon == polygon


@pytest.mark.parametrize("colour", ["red", "#12345", "#gggggg", ""])
def test_bad_colour_is_refused(colour):
    with pytest.raises(ValidationError, match="is not a colour of the form #rrggbb"):
        validate_colour(colour)
