"""Fixtures shared by the whole suite."""

import pytest
from django.core.management import call_command

from studies.management.commands.seed_demo import DEMO_BUNDLE, DEMO_SLUG


@pytest.fixture(autouse=True)
def _media_root(settings, tmp_path_factory):
    """Keep every test's uploaded and imported files out of the project folder."""
    settings.MEDIA_ROOT = tmp_path_factory.mktemp("media")


@pytest.fixture
def demo_study(db):
    """Import the demo study ofai-tube from its bundle (no other app's demo data)."""
    from studies.bundles import study_import
    from studies.models import Study

    return Study.objects.filter(slug=DEMO_SLUG).first() or study_import(
        directory=DEMO_BUNDLE, status=Study.LIVE
    )


@pytest.fixture
def seeded_demo(db, settings):
    """Run seed_demo with DEBUG on: the demo study, every app's demo data, the accounts."""
    from studies.models import Study

    settings.DEBUG = True
    call_command("seed_demo", stdout=open("/dev/null", "w"))  # noqa: SIM115
    return Study.objects.get(slug=DEMO_SLUG)


@pytest.fixture
def researcher(db):
    from tests.factories import ResearcherFactory

    return ResearcherFactory()


@pytest.fixture
def annotator(db):
    from tests.factories import AnnotatorFactory

    return AnnotatorFactory()


@pytest.fixture
def throttle_clock(monkeypatch):
    """Stop the throttles' clock (a one-item list holding the time, in seconds) to move it by hand."""
    from django.core.cache import cache
    from rest_framework.throttling import SimpleRateThrottle

    class Unexpiring:
        """The project's cache, keeping the throttles' histories however slowly the test runs."""

        def get(self, key, default=None):
            return cache.get(key, default)

        def set(self, key, value, timeout=None):
            # A history drops its old entries by the stopped clock; the cache's own expiry
            # would drop all of it by the real one.
            cache.set(key, value, None)

    clock = [1_800_000_000.0]
    monkeypatch.setattr(SimpleRateThrottle, "timer", lambda self: clock[0])
    monkeypatch.setattr(SimpleRateThrottle, "cache", Unexpiring())
    return clock
