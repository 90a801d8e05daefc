"""The tests that reach no database are marked ``nodb`` (.ci/run runs them on one database)."""

import pytest


def test_a_test_without_a_database_is_marked_nodb(request, settings, tmp_path):
    assert request.node.get_closest_marker("nodb") is not None


def test_a_test_asking_for_the_database_is_not_marked_nodb(request, db):
    assert request.node.get_closest_marker("nodb") is None


def test_a_test_whose_fixture_asks_for_the_database_is_not_marked_nodb(request, researcher):
    assert request.node.get_closest_marker("nodb") is None


@pytest.mark.django_db
def test_a_test_marked_django_db_is_not_marked_nodb(request):
    assert request.node.get_closest_marker("nodb") is None


@pytest.mark.django_db(transaction=True)
def test_a_transactional_test_is_not_marked_nodb(request):
    assert request.node.get_closest_marker("nodb") is None


def test_a_nodb_test_cannot_reach_the_database():
    from django.contrib.auth.models import User

    with pytest.raises(RuntimeError, match="Database access not allowed"):
        User.objects.count()
