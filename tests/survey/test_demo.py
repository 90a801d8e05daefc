"""The survey's demo data: 160 simulated participants (158 valid) spread over 16 cells."""

from collections import Counter

import pandas as pd
import pytest
from django.core.management import call_command

from survey.demo import demo_rows
from survey.models import Answer, Participant
from survey.selectors.exports import responses_table

pytestmark = pytest.mark.django_db


def test_seed_demo_stores_the_simulated_crowd(seeded_demo):
    people = Participant.objects.filter(study=seeded_demo)
    assert people.count() == 160
    assert people.filter(is_simulated=True, is_imported=False).count() == 160
    assert people.filter(attention_passed=False).count() == 2
    assert Counter(p.cell_id for p in people).most_common()[-1][1] == 10
    assert len({p.cell_id for p in people}) == 16
    assert Answer.objects.filter(participant__study=seeded_demo).count() == 320
    frame = responses_table(study=seeded_demo)
    expected = pd.DataFrame(demo_rows())
    expected["prefix"] = expected["prefix"].astype(int)
    expected["attention_passed"] = expected["attention_passed"] == "true"
    # q2 is exported in the study's object order; compare as sets.
    assert frame["participant"].tolist() == expected["participant"].tolist()
    assert frame["q1"].tolist() == expected["q1"].tolist()
    assert [set(v.split(";")) for v in frame["q2"]] == [set(v.split(";")) for v in expected["q2"]]
    assert frame["attention_passed"].sum() == 158


def test_seed_demo_twice_changes_nothing(seeded_demo):
    before = list(Participant.objects.values_list("pk", "cell_id", "attention_passed"))
    call_command("seed_demo", stdout=open("/dev/null", "w"))  # noqa: SIM115
    assert list(Participant.objects.values_list("pk", "cell_id", "attention_passed")) == before


def test_seed_demo_leaves_both_demo_studies_ready_for_prolific(seeded_demo):
    from studies.models import Study
    from studies.readiness import study_readiness

    for study in Study.objects.filter(slug__in=["ofai-tube", "tea-kitchen"]):
        assert study.status == Study.LIVE
        assert [f for f in study_readiness(study=study) if f.level == "error"] == []
        assert study.survey_settings.prolific_code_technical
