"""factory_boy factories for the study material and staff users."""

import factory
from django.contrib.auth.models import Group, User

from core.roles import ANNOTATOR, RESEARCHER
from studies.models import Monologue, Scene, SceneObject, Study, Utterance

SQUARE = [[0.1, 0.1], [0.3, 0.1], [0.3, 0.3], [0.1, 0.3]]
SVG = b'<svg xmlns="http://www.w3.org/2000/svg" width="400" height="300"><rect width="400" height="300" fill="#eee"/></svg>'


def _add_role(user: User, create: bool, name: str | None) -> None:
    if create and name:
        user.groups.add(Group.objects.get(name=name))


class UserFactory(factory.django.DjangoModelFactory):
    class Meta:
        model = User
        skip_postgeneration_save = True

    username = factory.Sequence(lambda n: f"user{n}")
    password = factory.django.Password("pw-for-tests")

    @factory.post_generation
    def role(self, create, extracted, **kwargs):
        """Add the user to the group named by role=..., if any."""
        _add_role(self, create, extracted)


class ResearcherFactory(UserFactory):
    username = factory.Sequence(lambda n: f"researcher{n}")
    is_staff = True

    @factory.post_generation
    def role(self, create, extracted, **kwargs):
        _add_role(self, create, extracted or RESEARCHER)


class AnnotatorFactory(UserFactory):
    # Never the demo's annotator1..3, which tests with the seeded demo hold as well.
    username = factory.Sequence(lambda n: f"annotator-{n}")

    @factory.post_generation
    def role(self, create, extracted, **kwargs):
        _add_role(self, create, extracted or ANNOTATOR)


class StudyFactory(factory.django.DjangoModelFactory):
    class Meta:
        model = Study

    slug = factory.Sequence(lambda n: f"study-{n}")
    title = factory.Sequence(lambda n: f"Study {n}")
    consent_text = "Do you agree to take part?"
    # Most tests send participants in, which only a live study lets through.
    status = Study.LIVE


class SceneFactory(factory.django.DjangoModelFactory):
    class Meta:
        model = Scene

    study = factory.SubFactory(StudyFactory)
    image = factory.django.FileField(filename="scene.svg", data=SVG)
    width = 400
    height = 300


class SceneObjectFactory(factory.django.DjangoModelFactory):
    class Meta:
        model = SceneObject

    study = factory.SubFactory(StudyFactory)
    slug = factory.Sequence(lambda n: f"object-{n}")
    label = factory.Sequence(lambda n: f"Object {n}")
    colour = "#1f77b4"
    order = factory.Sequence(lambda n: n + 1)
    polygon = factory.LazyFunction(lambda: [list(p) for p in SQUARE])


class MonologueFactory(factory.django.DjangoModelFactory):
    class Meta:
        model = Monologue

    study = factory.SubFactory(StudyFactory)
    slug = factory.Sequence(lambda n: f"m{n}")
    title = factory.Sequence(lambda n: f"Monologue {n}")
    order = factory.Sequence(lambda n: n + 1)


class UtteranceFactory(factory.django.DjangoModelFactory):
    class Meta:
        model = Utterance

    monologue = factory.SubFactory(MonologueFactory)
    order = factory.Sequence(lambda n: n + 1)
    text = "Take the tube with your right hand."


TUBES_UTTERANCES = ("Take the tube and put it in the box.", "Now close it.")


def tubes_study(*, utterances=TUBES_UTTERANCES, box_aliases="", **study_fields):
    """Return the small study of the annotation page's tests: a tube, a box, one monologue."""
    study = StudyFactory(slug="tubes", **study_fields)
    SceneFactory(study=study)
    SceneObjectFactory(study=study, slug="tube", label="Tube", colour="#1f77b4", order=1)
    SceneObjectFactory(
        study=study,
        slug="box",
        label="Box",
        colour="#8c564b",
        order=2,
        aliases=box_aliases,
        polygon=[[0.6, 0.6], [0.9, 0.6], [0.9, 0.9], [0.6, 0.9]],
    )
    monologue = MonologueFactory(study=study, slug="m1", title="First monologue", order=1)
    for order, text in enumerate(utterances, start=1):
        UtteranceFactory(monologue=monologue, order=order, text=text)
    return study
