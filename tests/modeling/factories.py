"""factory_boy factory of model runs (a failed run needs no evaluation)."""

import factory

from modeling.models import ModelRun
from tests.factories import StudyFactory


class FailedModelRunFactory(factory.django.DjangoModelFactory):
    class Meta:
        model = ModelRun

    study = factory.SubFactory(StudyFactory)
    fingerprint = factory.Sequence(lambda n: f"{n:064x}")
    status = ModelRun.Status.FAILED
    error = "linguistic.csv:2: N + M + T = 0.5, not 1 (within 1e-06)"
