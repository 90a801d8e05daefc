"""The media store of a deployment on several hosts: an S3 bucket, served through the app."""

from urllib.parse import urljoin

from django.conf import settings
from django.utils.encoding import filepath_to_uri
from storages.backends.s3 import S3Storage


class S3MediaStorage(S3Storage):
    """Keep study media in an S3 bucket, addressed by the app's own media URLs."""

    def url(self, name, parameters=None, expire=None, http_method=None):
        """Return the app's URL of stored file name, whose view checks who may have it."""
        # Never the bucket's own (presigned) URL: every medium is served by a view that applies
        # the participant's and the role's rules and the sandbox headers; the bucket stays
        # private and the pages' Content-Security-Policy keeps media-src 'self'.
        return urljoin(settings.MEDIA_URL, filepath_to_uri(name).lstrip("/"))
