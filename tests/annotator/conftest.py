"""Fixtures of the annotator tests: a small study with two objects and one monologue."""

import pytest

from annotator.cues import cue_kinds_ensure
from annotator.models import AnnotationSettings
from tests.factories import (
    AnnotatorFactory,
    MonologueFactory,
    SceneObjectFactory,
    StudyFactory,
    UtteranceFactory,
)
from tests.studies.timed import timed_recording


@pytest.fixture
def small_study(db):
    """Return a study with objects tube and box and a monologue of two utterances."""
    study = StudyFactory(slug="small")
    tube = SceneObjectFactory(study=study, slug="tube", order=1)
    box = SceneObjectFactory(study=study, slug="box", order=2)
    monologue = MonologueFactory(study=study, slug="m1", order=1)
    u1 = UtteranceFactory(monologue=monologue, order=1, text="Take the tube and put it in the box.")
    u2 = UtteranceFactory(monologue=monologue, order=2, text="Now close it.")
    return {"study": study, "tube": tube, "box": box, "monologue": monologue, "u1": u1, "u2": u2}


@pytest.fixture
def cue_study(small_study):
    """Return small_study with both layers and a recording: words of 0.25 s, 0.3 s pauses.

    Utterance 1 (9 words) is spoken from 0.3 to 2.55 s, utterance 2 (3 words) from 2.85 to
    3.6 s; the recording lasts 3.9 s.
    """
    study = small_study["study"]
    AnnotationSettings.objects.create(study=study, layers="both")
    timed_recording(small_study["monologue"])
    kinds = {kind.name: kind for kind in cue_kinds_ensure(study=study)}
    return {**small_study, "kinds": kinds}


@pytest.fixture
def other_annotator(db):
    return AnnotatorFactory()


@pytest.fixture
def annotated_demo(demo_study, settings):
    """Return the demo study with the demo accounts and only this app's demo annotations."""
    import io

    from annotator.demo import seed_demo
    from studies.demo_accounts import demo_accounts_create

    settings.DEBUG = True
    demo_accounts_create()
    seed_demo(study=demo_study, stdout=io.StringIO())
    return demo_study
