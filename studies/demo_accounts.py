"""Demo accounts for a development installation (never created with DEBUG off)."""

from django.contrib.auth.models import Group, User
from django.db import transaction

from core.roles import ANNOTATOR, RESEARCHER

# Fixed and printed, because they only ever exist on a DEBUG installation for trying the app.
# The demo researcher, who owns the demo studies.
DEMO_RESEARCHER = "researcher"
DEMO_ACCOUNTS = (
    (DEMO_RESEARCHER, "demo-researcher", RESEARCHER),
    ("annotator1", "demo-annotator1", ANNOTATOR),
    ("annotator2", "demo-annotator2", ANNOTATOR),
    ("annotator3", "demo-annotator3", ANNOTATOR),
)


@transaction.atomic
def demo_accounts_create() -> list[tuple[str, str, str]]:
    """Create the demo accounts that do not exist yet and return (username, password, role)."""
    for username, password, role in DEMO_ACCOUNTS:
        user, created = User.objects.get_or_create(
            username=username, defaults={"is_staff": role == RESEARCHER}
        )
        if created:
            user.set_password(password)
            user.save(update_fields=["password"])
        user.groups.add(Group.objects.get(name=role))
    return list(DEMO_ACCOUNTS)
