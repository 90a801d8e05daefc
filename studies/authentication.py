"""How a request's user is loaded: with the roles they hold, in the query that loads them."""

from django.contrib.auth import get_user_model
from django.contrib.auth.backends import ModelBackend
from django.utils.translation import gettext_lazy as _
from rest_framework import exceptions
from rest_framework.authentication import TokenAuthentication
from rest_framework.authtoken.models import Token

from studies.roles import copy_roles, role_flags, with_roles


class RoleModelBackend(ModelBackend):
    """Django's model backend, reading a session's user together with their roles."""

    def get_user(self, user_id):
        users = with_roles(get_user_model()._default_manager)
        user = users.filter(pk=user_id).first()
        return user if user is not None and self.user_can_authenticate(user) else None


class RoleTokenAuthentication(TokenAuthentication):
    """DRF's token authentication, reading the token's user together with their roles."""

    def authenticate_credentials(self, key):
        # DRF's own checks and messages.
        token = (
            Token.objects.select_related("user")
            .annotate(**role_flags("user_id"))
            .filter(key=key)
            .first()
        )
        if token is None:
            raise exceptions.AuthenticationFailed(_("Invalid token."))
        if not token.user.is_active:
            raise exceptions.AuthenticationFailed(_("User inactive or deleted."))
        copy_roles(token, token.user)
        return token.user, token
