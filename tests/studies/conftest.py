import pytest

from tests.factories import SceneFactory, StudyFactory


@pytest.fixture
def study(db):
    """Return a study with its scene and nothing else."""
    study = StudyFactory()
    SceneFactory(study=study)
    return study
