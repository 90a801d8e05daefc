"""Completion codes: the unique code each participation that ends is given."""

import secrets

from survey.models import Participant


def completion_codes(n: int) -> list[str]:
    """Return n distinct completion codes that no participant holds yet, in few queries."""
    codes: list[str] = []
    while len(codes) < n:
        fresh = {"GV" + secrets.token_hex(4).upper() for _ in range(n - len(codes))} - set(codes)
        taken = set(
            Participant.objects.filter(completion_code__in=fresh).values_list(
                "completion_code", flat=True
            )
        )
        codes += sorted(fresh - taken)
    return codes
