"""URL routes of the modeling app (pages and API under the app's own prefixes)."""

urlpatterns: list = []
