"""Admin of what every app uses: the API-token list, restricted, in a module of its own."""

from core import token_admin  # noqa: F401
