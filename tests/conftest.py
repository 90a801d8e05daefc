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

    return Study.objects.filter(slug=DEMO_SLUG).first() or study_import(directory=DEMO_BUNDLE)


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
