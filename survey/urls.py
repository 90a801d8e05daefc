"""URL routes of the survey app (pages and API under the app's own prefixes)."""

urlpatterns: list = []
