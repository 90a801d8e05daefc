"""A small study whose material passes every readiness check, for the builder's tests."""

from django.core.files.base import ContentFile

from studies.models import DistractorScene
from tests.factories import (
    MonologueFactory,
    SceneFactory,
    SceneObjectFactory,
    StudyFactory,
    UtteranceFactory,
)
from tests.media import mp3_silence
from tests.survey.factories import prolific_codes

LEFT = [[0.1, 0.1], [0.3, 0.1], [0.3, 0.3], [0.1, 0.3]]
RIGHT = [[0.6, 0.6], [0.8, 0.6], [0.8, 0.8], [0.6, 0.8]]


def audio(name: str = "u.mp3", seconds: float = 0.48) -> ContentFile:
    return ContentFile(mp3_silence(seconds), name=name)


def clean_study(**fields):
    """Return a draft study with a scene, two objects, two monologues with audio, a distractor."""
    study = StudyFactory(**{"status": "draft", "guidelines": "Underline every mention.", **fields})
    SceneFactory(study=study)
    SceneObjectFactory(study=study, slug="ball", label="Ball", order=1, polygon=LEFT)
    SceneObjectFactory(study=study, slug="box", label="Box", order=2, polygon=RIGHT)
    for m in (1, 2):
        monologue = MonologueFactory(study=study, slug=f"m{m}", title=f"Monologue {m}", order=m)
        for u in (1, 2):
            UtteranceFactory(monologue=monologue, order=u, audio=audio(f"m{m}u{u}.mp3"))
    DistractorScene.objects.create(
        study=study, label="Other room", order=1, image=ContentFile(b"<svg/>", name="d.svg")
    )
    prolific_codes(study)
    return study
