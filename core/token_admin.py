"""The admin's API-token list, read-only and by prefix: keys are made and seen on /tokens/."""

from django.contrib import admin
from django.db.models import Q
from rest_framework.authtoken.admin import TokenAdmin
from rest_framework.authtoken.models import TokenProxy

from core.roles import ROBOT
from core.tokens import key_prefix

admin.site.unregister(TokenProxy)


@admin.register(TokenProxy)
class RestrictedTokenAdmin(TokenAdmin):
    """List tokens without their keys; a researcher sees only their own and the robots'.

    Nothing here shows a key: no key column, no page of a single token (whose title and
    breadcrumbs would print it), no adding, changing or deleting, which the token page does
    (creating and showing a key once, revoking). Superusers see every account's token.
    """

    list_display = ("prefix", "user", "created")
    list_display_links = None

    @admin.display(description="Key")
    def prefix(self, token: TokenProxy) -> str:
        return key_prefix(token.key)

    def get_queryset(self, request):
        tokens = super().get_queryset(request).select_related("user")
        if request.user.is_superuser:
            return tokens
        return tokens.filter(
            Q(user=request.user) | Q(user__groups__name=ROBOT, user__is_superuser=False)
        ).distinct()

    def has_view_permission(self, request, obj=None) -> bool:
        return obj is None and super().has_view_permission(request)

    def has_add_permission(self, request) -> bool:
        return False

    def has_change_permission(self, request, obj=None) -> bool:
        return False

    def has_delete_permission(self, request, obj=None) -> bool:
        return False
