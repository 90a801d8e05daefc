"""A private S3 bucket on moto's in-process S3, as the study media store of MEDIA_STORAGE=s3."""

import contextlib
from pathlib import Path

import boto3
from moto import mock_aws

BUCKET = "givenness-test-media"


@contextlib.contextmanager
def media_bucket(settings):
    """Keep media in a private bucket while the block runs; yield the bucket's S3 client.

    Fails if anything was written to the media folder past the storage meanwhile.
    """
    with mock_aws():
        s3 = boto3.client("s3", region_name="us-east-1")
        s3.create_bucket(Bucket=BUCKET)
        settings.STORAGES = {
            **settings.STORAGES,
            "default": {
                "BACKEND": "studies.storage.S3MediaStorage",
                "OPTIONS": {
                    "bucket_name": BUCKET,
                    "region_name": "us-east-1",
                    "access_key": "test",
                    "secret_key": "test",
                    "file_overwrite": False,
                },
            },
        }
        yield s3
    files = [p for p in Path(settings.MEDIA_ROOT).rglob("*") if p.is_file()]
    assert files == [], f"written to the media folder past the storage: {files}"


def bucket_keys(s3, prefix: str = "") -> set[str]:
    """Return the names of the bucket's objects under prefix."""
    listed = s3.list_objects_v2(Bucket=BUCKET, Prefix=prefix)
    return {item["Key"] for item in listed.get("Contents", [])}
