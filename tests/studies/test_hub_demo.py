"""The demo study is live and passes its readiness check with warnings only."""

import io

import pytest
from django.core.management import call_command
from django.urls import reverse

from studies.models import Study
from studies.readiness import WARNING, study_readiness
from tests.factories import ResearcherFactory
from tests.survey.factories import prolific_codes

pytestmark = pytest.mark.django_db


def test_the_seeded_demo_is_live_with_only_hotspot_warnings(seeded_demo):
    assert seeded_demo.status == Study.LIVE
    findings = study_readiness(study=seeded_demo)
    assert {f.level for f in findings} == {WARNING}
    # Three demo hotspots are too small to tap on a phone and two of them overlap.
    assert sum("smaller than 24 x 24 px" in f.message for f in findings) == 3
    assert sum(" overlap: " in f.message for f in findings) == 1


def test_an_imported_bundle_is_a_draft_unless_asked(demo_study):
    from studies.bundles import study_import
    from studies.management.commands.seed_demo import DEMO_BUNDLE

    assert study_import(directory=DEMO_BUNDLE, slug="copy-1").status == Study.DRAFT
    assert study_import(directory=DEMO_BUNDLE, slug="copy-2", status="live").status == Study.LIVE
    out = io.StringIO()
    call_command("study_import", str(DEMO_BUNDLE), "--slug", "copy-3", "--live", stdout=out)
    assert "(live)" in out.getvalue()
    assert Study.objects.get(slug="copy-3").status == Study.LIVE
    call_command("study_import", str(DEMO_BUNDLE), "--slug", "copy-4", stdout=out)
    assert Study.objects.get(slug="copy-4").status == Study.DRAFT


def test_the_demo_page_offers_close_and_lists_its_warnings(client, demo_study):
    prolific_codes(demo_study)  # as seed_demo leaves it
    client.force_login(ResearcherFactory())
    page = client.get(reverse("study-page", args=[demo_study.slug])).content.decode()
    assert ">Close</button>" in page
    # Four about hotspots; the audio may add one about Safari (OGG recordings).
    assert page.count('class="finding warning"') >= 4
    assert 'class="finding error"' not in page


def test_studies_made_before_the_life_cycle_become_live_and_new_ones_drafts():
    from importlib import import_module

    from django.db import migrations

    operations = import_module("studies.migrations.0004_study_status").Migration.operations
    status = [op for op in operations if getattr(op, "name", "") == "status"]
    assert [type(op) for op in status] == [migrations.AddField, migrations.AlterField]
    assert [op.field.default for op in status] == [Study.LIVE, Study.DRAFT]
