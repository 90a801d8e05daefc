"""URL routes of the annotator app (pages and API under the app's own prefixes)."""

urlpatterns: list = []
