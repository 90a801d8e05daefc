"""How a request's user is loaded: with the roles they hold, in the query that loads them."""

from django.contrib.auth.backends import ModelBackend
from django.utils.translation import gettext_lazy as _
from rest_framework import exceptions
from rest_framework.authentication import TokenAuthentication
from rest_framework.authtoken.models import Token

from studies.roles import user_with_roles


class RoleModelBackend(ModelBackend):
    """Django's model backend, reading a session's user together with their roles."""

    def get_user(self, user_id):
        user = user_with_roles(pk=user_id)
        return user if user is not None and self.user_can_authenticate(user) else None


class RoleTokenAuthentication(TokenAuthentication):
    """DRF's token authentication, reading the token's user together with their roles."""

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
        user = user_with_roles(token=key)
        if user is None:
            return None
        token = Token.from_db(Token.objects.db, ["key", "user_id"], [user.token_key, user.pk])
        token.user = user
        return token
