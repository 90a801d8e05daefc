"""factory_boy factories for the annotator's models."""

import factory

from annotator.models import Assignment, Mention, Submission
from tests.factories import AnnotatorFactory, MonologueFactory, UtteranceFactory


class MentionFactory(factory.django.DjangoModelFactory):
    class Meta:
        model = Mention
        skip_postgeneration_save = True

    annotator = factory.SubFactory(AnnotatorFactory)
    utterance = factory.SubFactory(UtteranceFactory)
    start = 0
    end = 4
    text = factory.LazyAttribute(lambda m: m.utterance.text[m.start : m.end])

    @factory.post_generation
    def objects(self, create, extracted, **kwargs):
        if create and extracted:
            self.objects_linked.set(extracted)


class SubmissionFactory(factory.django.DjangoModelFactory):
    class Meta:
        model = Submission

    annotator = factory.SubFactory(AnnotatorFactory)
    monologue = factory.SubFactory(MonologueFactory)


class AssignmentFactory(factory.django.DjangoModelFactory):
    class Meta:
        model = Assignment

    annotator = factory.SubFactory(AnnotatorFactory)
    monologue = factory.SubFactory(MonologueFactory)
