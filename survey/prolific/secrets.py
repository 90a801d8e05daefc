"""The Prolific API token at rest: encrypted with the deployment's Fernet key, never shown again."""

import base64
import hashlib

from cryptography.fernet import Fernet, InvalidToken
from django.conf import settings

NO_KEY = (
    "This server has no key to store a Prolific token with (PROLIFIC_TOKEN_KEY): whoever runs "
    "it sets one (docs/deploy.md); until then, recruit on Prolific by hand."
)
UNREADABLE = (
    "The stored Prolific token cannot be read with this server's key (PROLIFIC_TOKEN_KEY was "
    "changed): paste the token again."
)


class TokenKeyMissing(Exception):
    """The deployment has no key, so no token can be stored or read."""


def _fernet() -> Fernet:
    key = settings.PROLIFIC_TOKEN_KEY
    if not key and settings.DEBUG:
        # Development only: a key derived from the (development) secret key.
        digest = hashlib.sha256(f"prolific-token:{settings.SECRET_KEY}".encode()).digest()
        key = base64.urlsafe_b64encode(digest).decode()
    if not key:
        raise TokenKeyMissing(NO_KEY)
    return Fernet(key)


def token_key_available() -> bool:
    """Return whether this deployment can store a Prolific token."""
    try:
        _fernet()
    except TokenKeyMissing:
        return False
    return True


def token_encrypt(token: str) -> str:
    """Return token encrypted with the deployment's key, as text for the database."""
    return _fernet().encrypt(token.encode()).decode()


def token_decrypt(stored: str) -> str:
    """Return the token stored encrypted; raise TokenKeyMissing when it cannot be read."""
    try:
        return _fernet().decrypt(stored.encode()).decode()
    except InvalidToken:
        raise TokenKeyMissing(UNREADABLE) from None
