"""The OpenAPI schema and its documentation page are served by the app itself."""

import re

import pytest
import yaml

pytestmark = pytest.mark.django_db


def test_docs_page_loads_everything_from_this_server(client):
    response = client.get("/api/docs/")
    assert response.status_code == 200
    urls = re.findall(r'(?:src|href)="([^"]+)"', response.content.decode())
    assert urls, "the page should load Swagger UI"
    assert all(url.startswith("/") for url in urls), urls
    for url in urls:
        assert client.get(url).status_code == 200, url


def test_schema_documents_every_api(client):
    response = client.get("/api/schema/")
    assert response.status_code == 200
    paths = yaml.safe_load(response.content)["paths"]
    assert "/api/engine/observe" in paths
    assert "/api/annotator/mentions/" in paths


def test_schema_generates_without_warnings(tmp_path):
    from django.core.management import call_command

    call_command(
        "spectacular", "--validate", "--fail-on-warn", "--file", str(tmp_path / "schema.yml")
    )
    assert (tmp_path / "schema.yml").stat().st_size > 1000
