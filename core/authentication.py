"""How a token's user is loaded: DRF's token authentication with a hook for reading more with it."""

from django.utils.translation import gettext_lazy as _
from rest_framework import exceptions
from rest_framework.authentication import TokenAuthentication
from rest_framework.authtoken.models import Token


class RoleTokenAuthentication(TokenAuthentication):
    """DRF's token authentication, with the token's look-up a method subclasses can extend."""

    def authenticate_credentials(self, key):
        # DRF's own checks and messages.
        token = self.token_for(key)
        if token is None:
            raise exceptions.AuthenticationFailed(_("Invalid token."))
        if not token.user.is_active:
            raise exceptions.AuthenticationFailed(_("User inactive or deleted."))
        return token.user, token

    def token_for(self, key: str) -> Token | None:
        """Return token key with its user loaded, or None; subclasses may read more with it."""
        return Token.objects.select_related("user").filter(key=key).first()
