"""Studies belong to their researchers: the membership services, the rule, the people page."""

import io
import re
import zipfile
from pathlib import Path

import pytest
from django.core.management import call_command
from django.db import IntegrityError, transaction
from django.test import Client
from django.urls import reverse

from studies.access import studies_for, study_access
from studies.memberships import (
    ANALYST,
    COLLABORATOR,
    OWNER,
    MembershipRefused,
    membership_add,
    membership_remove,
    membership_role_set,
    ownership_hand,
    study_owner_give,
)
from studies.models import Study, StudyMembership
from studies.selectors import study_list
from studies.study_services import study_create, study_duplicate
from tests.factories import AnnotatorFactory, ResearcherFactory, StudyFactory, UserFactory

pytestmark = pytest.mark.django_db

DEMO_BUNDLE = Path(__file__).resolve().parents[2] / "studies" / "demo" / "ofai-tube"


@pytest.fixture
def owner():
    return ResearcherFactory(username="olga")


@pytest.fixture
def study(owner):
    study = StudyFactory(slug="owned")
    study_owner_give(study=study, owner=owner)
    return study


def roles(study: Study) -> dict[str, str]:
    return dict(study.memberships.values_list("user__username", "role"))


def signed_in(user) -> Client:
    client = Client()
    client.force_login(user)
    return client


# The services


def test_a_collaborator_and_an_analyst_are_added(study):
    ResearcherFactory(username="carl")
    ResearcherFactory(username="ann")
    membership_add(study=study, username="carl", role=COLLABORATOR)
    membership_add(study=study, username=" ann ", role=ANALYST)
    assert roles(study) == {"olga": OWNER, "carl": COLLABORATOR, "ann": ANALYST}


@pytest.mark.parametrize(
    ("username", "role", "message"),
    [
        ("nobody", COLLABORATOR, "There is no account named “nobody”."),
        ("anna-annotator", COLLABORATOR, "anna-annotator is not a researcher"),
        ("carl", OWNER, "Choose a role: collaborator or analyst."),
        ("carl", "boss", "Choose a role: collaborator or analyst."),
        ("olga", ANALYST, "olga is already a member of this study (owner)."),
    ],
    ids=["unknown", "not-a-researcher", "owner-role", "unknown-role", "already-a-member"],
)
def test_a_bad_addition_is_refused_and_changes_nothing(study, username, role, message):
    AnnotatorFactory(username="anna-annotator")
    ResearcherFactory(username="carl")
    with pytest.raises(MembershipRefused, match=re.escape(message)):
        membership_add(study=study, username=username, role=role)
    assert roles(study) == {"olga": OWNER}


def test_nobody_is_added_to_an_unclaimed_study():
    study = StudyFactory()
    ResearcherFactory(username="carl")
    with pytest.raises(MembershipRefused, match="Nobody owns this study yet: claim it"):
        membership_add(study=study, username="carl", role=COLLABORATOR)
    assert not study.memberships.exists()


def test_roles_change_but_the_owners_only_by_a_hand_over(study):
    ResearcherFactory(username="carl")
    membership_add(study=study, username="carl", role=COLLABORATOR)
    membership_role_set(study=study, username="carl", role=ANALYST)
    assert roles(study)["carl"] == ANALYST
    with pytest.raises(MembershipRefused, match="The owner's role cannot be changed"):
        membership_role_set(study=study, username="olga", role=ANALYST)
    with pytest.raises(MembershipRefused, match="nobody is not a member of this study"):
        membership_role_set(study=study, username="nobody", role=ANALYST)
    assert roles(study) == {"olga": OWNER, "carl": ANALYST}


def test_the_owner_cannot_remove_themself_while_owner(study):
    ResearcherFactory(username="carl")
    membership_add(study=study, username="carl", role=COLLABORATOR)
    with pytest.raises(MembershipRefused, match="The owner cannot be removed while they own"):
        membership_remove(study=study, username="olga")
    membership_remove(study=study, username="carl")
    assert roles(study) == {"olga": OWNER}


def test_ownership_is_handed_to_a_collaborator_only(study):
    ResearcherFactory(username="carl")
    ResearcherFactory(username="ann")
    membership_add(study=study, username="carl", role=COLLABORATOR)
    membership_add(study=study, username="ann", role=ANALYST)
    with pytest.raises(MembershipRefused, match="make ann a collaborator first"):
        ownership_hand(study=study, username="ann")
    with pytest.raises(MembershipRefused, match="olga owns this study already"):
        ownership_hand(study=study, username="olga")
    ownership_hand(study=study, username="carl")
    assert roles(study) == {"olga": COLLABORATOR, "carl": OWNER, "ann": ANALYST}


def test_the_database_holds_one_owner_and_one_place_per_researcher(study, owner):
    other = ResearcherFactory()
    with pytest.raises(IntegrityError), transaction.atomic():
        StudyMembership.objects.create(study=study, user=other, role=OWNER)
    with pytest.raises(IntegrityError), transaction.atomic():
        StudyMembership.objects.create(study=study, user=owner, role=ANALYST)
    with pytest.raises(MembershipRefused, match="This study has an owner already"):
        study_owner_give(study=study, owner=other)


# The rule


def test_researchers_see_their_studies_and_unclaimed_ones_superusers_all(study, owner):
    unclaimed = StudyFactory(slug="unclaimed")
    analyst, stranger = ResearcherFactory(), ResearcherFactory()
    membership_add(study=study, username=analyst.username, role=ANALYST)
    superuser = UserFactory(is_superuser=True)
    assert set(studies_for(owner)) == {study, unclaimed}
    assert set(studies_for(stranger)) == {unclaimed}
    assert set(studies_for(analyst, write=True)) == {unclaimed}
    assert set(studies_for(superuser)) == {study, unclaimed}
    assert not studies_for(AnnotatorFactory()).exists()
    assert study_access(stranger, "owned") is None
    assert study_access(analyst, "owned").may_write is False
    assert study_access(owner, "owned").may_manage_people is True
    assert study_access(superuser, "owned").may_manage_people is True
    assert [s.slug for s in study_list(user=stranger)] == ["unclaimed"]


def test_the_home_page_lists_only_the_researchers_studies(study, owner):
    StudyFactory(slug="theirs-too")  # unclaimed: every researcher's until claimed
    other = StudyFactory(slug="someone-elses")
    study_owner_give(study=other, owner=ResearcherFactory())
    page = signed_in(owner).get(reverse("home")).content.decode()
    assert 'data-study="owned"' in page and 'data-study="theirs-too"' in page
    assert 'data-study="someone-elses"' not in page
    everything = signed_in(UserFactory(is_superuser=True)).get(reverse("home")).content.decode()
    assert 'data-study="someone-elses"' in everything


def test_another_researchers_study_is_not_found_and_an_analysts_writes_are_refused(study):
    stranger, analyst = ResearcherFactory(), ResearcherFactory()
    membership_add(study=study, username=analyst.username, role=ANALYST)
    edit = reverse("study-edit", args=["owned"])
    assert signed_in(stranger).get(edit).status_code == 404
    assert signed_in(stranger).get(reverse("survey:dashboard", args=["owned"])).status_code == 404
    assert signed_in(analyst).get(edit).status_code == 200
    refused = signed_in(analyst).post(edit, {"title": "Taken over"})
    assert refused.status_code == 403
    assert "Changing this study is for <strong>the study&#x27;s owner" in refused.content.decode()
    study.refresh_from_db()
    assert study.title != "Taken over"


# New studies belong to whoever made them


def test_a_new_study_and_a_copy_are_owned_by_whoever_made_them(study, owner):
    made = study_create(slug="fresh", title="Fresh", owner=owner)
    copier = ResearcherFactory()
    copy = study_duplicate(study=study, slug="copied", title="Copied", owner=copier)
    assert roles(made) == {"olga": OWNER}
    assert roles(copy) == {copier.username: OWNER}


def test_the_new_study_page_makes_its_creator_the_owner(owner):
    response = signed_in(owner).post(reverse("study-new"), {"slug": "mine", "title": "Mine"})
    assert response.status_code == 302
    assert roles(Study.objects.get(slug="mine")) == {"olga": OWNER}


def test_an_imported_bundle_is_owned_by_whoever_uploaded_it(owner):
    archive = io.BytesIO()
    with zipfile.ZipFile(archive, "w") as bundle:
        for path in DEMO_BUNDLE.rglob("*"):
            if path.is_file():
                bundle.write(path, path.relative_to(DEMO_BUNDLE).as_posix())
    archive.seek(0)
    archive.name = "ofai-tube.zip"
    response = signed_in(owner).post(
        reverse("study-bundle-import"), {"bundle": archive, "slug": "imported"}
    )
    assert response.status_code == 302, response.content
    assert roles(Study.objects.get(slug="imported")) == {"olga": OWNER}


def test_study_import_takes_an_owner(owner):
    call_command("study_import", str(DEMO_BUNDLE), "--owner", "olga", stdout=io.StringIO())
    assert roles(Study.objects.get(slug="ofai-tube")) == {"olga": OWNER}


def test_study_import_refuses_an_owner_who_is_no_researcher():
    AnnotatorFactory(username="anna")
    with pytest.raises(Exception, match="--owner: anna is not a researcher's username"):
        call_command("study_import", str(DEMO_BUNDLE), "--owner", "anna", stdout=io.StringIO())
    assert not Study.objects.exists()


def test_seed_demo_makes_the_demo_researcher_the_owner(seeded_demo):
    assert roles(seeded_demo) == {"researcher": OWNER}
    assert roles(Study.objects.get(slug="tea-kitchen")) == {"researcher": OWNER}


# The people page


def people(slug: str = "owned") -> str:
    return reverse("study-people", args=[slug])


def test_the_owner_adds_changes_and_removes_people_on_the_page(study, owner):
    ResearcherFactory(username="carl")
    client = signed_in(owner)
    added = client.post(people(), {"action": "add", "username": "carl", "role": ANALYST})
    assert added.status_code == 302
    page = client.get(people()).content.decode()
    assert 'data-member="carl" data-role="analyst"' in page
    client.post(people(), {"action": "role", "username": "carl", "role": COLLABORATOR})
    assert roles(study)["carl"] == COLLABORATOR
    client.post(people(), {"action": "hand", "username": "carl"})
    assert roles(study) == {"olga": COLLABORATOR, "carl": OWNER}


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"action": "add", "username": "nobody", "role": ANALYST}, "no account named"),
        (
            {"action": "add", "username": "", "role": ANALYST},
            "Give the researcher&#x27;s username.",
        ),
        ({"action": "add", "username": "carl", "role": OWNER}, "Choose a role"),
        ({"action": "remove", "username": "olga"}, "The owner cannot be removed"),
        ({"action": "hand", "username": "olga"}, "olga owns this study already."),
        ({"action": "fire", "username": "olga"}, "Select a valid choice."),
    ],
    ids=["unknown", "no-username", "owner-role", "remove-owner", "hand-to-self", "bad-action"],
)
def test_a_bad_change_on_the_page_says_why_and_changes_nothing(study, owner, data, message):
    ResearcherFactory(username="carl")
    response = signed_in(owner).post(people(), data)
    assert response.status_code == 400
    page = response.content.decode()
    assert message in page and "Nothing was changed." in page
    assert roles(study) == {"olga": OWNER}


def test_only_the_owner_changes_people(study):
    collaborator, analyst = ResearcherFactory(), ResearcherFactory()
    membership_add(study=study, username=collaborator.username, role=COLLABORATOR)
    membership_add(study=study, username=analyst.username, role=ANALYST)
    ResearcherFactory(username="carl")
    for user in (collaborator, analyst):
        client = signed_in(user)
        assert client.get(people()).status_code == 200
        assert "Add a researcher" not in client.get(people()).content.decode()
        answer = client.post(people(), {"action": "add", "username": "carl", "role": ANALYST})
        assert answer.status_code == 403
    superuser = signed_in(UserFactory(is_superuser=True))
    superuser.post(people(), {"action": "add", "username": "carl", "role": ANALYST})
    assert roles(study)["carl"] == ANALYST
    assert signed_in(ResearcherFactory()).get(people()).status_code == 404


def test_an_unclaimed_study_is_claimed_on_its_people_page():
    StudyFactory(slug="old")
    first, second = ResearcherFactory(), ResearcherFactory()
    page = signed_in(first).get(people("old")).content.decode()
    assert "Nobody owns this study yet" in page
    assert signed_in(first).post(people("old"), {"action": "claim"}).status_code == 302
    assert roles(Study.objects.get(slug="old")) == {first.username: OWNER}
    assert signed_in(second).get(people("old")).status_code == 404


def test_an_analyst_reads_the_study_page_without_its_buttons_that_change_it(study):
    analyst = ResearcherFactory()
    membership_add(study=study, username=analyst.username, role=ANALYST)
    page = signed_in(analyst).get(reverse("study-page", args=["owned"])).content.decode()
    assert "You are an analyst of this study" in page
    assert reverse("study-close", args=["owned"]) not in page
    assert reverse("survey:test-run", args=["owned"]) not in page
    assert reverse("survey:dashboard", args=["owned"]) in page


def test_the_admin_keeps_to_the_same_rule(study, owner):
    stranger, analyst = ResearcherFactory(is_staff=True), ResearcherFactory(is_staff=True)
    membership_add(study=study, username=analyst.username, role=ANALYST)
    owner.is_staff = True
    owner.save(update_fields=["is_staff"])
    change = reverse("admin:studies_study_change", args=[study.pk])
    delete = reverse("admin:studies_study_delete", args=[study.pk])
    listed = signed_in(stranger).get(reverse("admin:studies_study_changelist")).content.decode()
    assert "owned" not in listed
    assert signed_in(stranger).get(change).status_code == 302  # "does not exist", to the index
    assert signed_in(stranger).post(delete, {"post": "yes"}).status_code == 302
    assert signed_in(analyst).get(change).status_code == 200  # to read, without a save button
    assert 'name="_save"' not in signed_in(analyst).get(change).content.decode()
    assert signed_in(analyst).post(delete, {"post": "yes"}).status_code == 403
    assert Study.objects.filter(pk=study.pk).exists()
    assert 'name="_save"' in signed_in(owner).get(change).content.decode()
