"""seed_demo loads the demo once; running it again changes nothing."""

import io

import pytest
from django.contrib.auth.models import User
from django.core.management import call_command

from studies.models import Study

pytestmark = pytest.mark.django_db


def database_dump() -> str:
    out = io.StringIO()
    call_command(
        "dumpdata",
        "--natural-foreign",
        "--exclude=contenttypes",
        "--exclude=auth.permission",
        "--exclude=sessions",
        "--exclude=admin.logentry",
        stdout=out,
    )
    return out.getvalue()


def test_seed_demo_twice_gives_the_same_database(settings):
    settings.DEBUG = True
    out = io.StringIO()
    call_command("seed_demo", stdout=out)
    first = database_dump()
    call_command("seed_demo", stdout=io.StringIO())
    assert database_dump() == first
    assert "researcher  / demo-researcher" in out.getvalue()
    assert Study.objects.filter(slug="ofai-tube").count() == 1
    assert Study.objects.filter(slug="tea-kitchen").count() == 1


def test_seed_demo_creates_the_demo_accounts_with_debug_on(settings):
    settings.DEBUG = True
    call_command("seed_demo", stdout=io.StringIO())
    researcher = User.objects.get(username="researcher")
    assert researcher.check_password("demo-researcher")
    assert researcher.groups.filter(name="researcher").exists()
    for n in (1, 2, 3):
        annotator = User.objects.get(username=f"annotator{n}")
        assert annotator.groups.filter(name="annotator").exists()


def test_seed_demo_creates_no_accounts_with_debug_off(settings):
    settings.DEBUG = False
    out = io.StringIO()
    call_command("seed_demo", stdout=out)
    assert not User.objects.exists()
    assert "DEBUG is off: no demo accounts were created." in out.getvalue()
    assert Study.objects.filter(slug="ofai-tube").exists()
