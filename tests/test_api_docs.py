"""The OpenAPI schema and its documentation page are served by the app itself, to researchers."""

import re

import pytest
import yaml
from django.test import Client

from tests.factories import AnnotatorFactory

pytestmark = pytest.mark.django_db


def test_docs_page_loads_everything_from_this_server(rclient):
    client = rclient
    response = client.get("/api/docs/")
    assert response.status_code == 200
    # What the page loads (scripts, style sheets, icon), not the links it offers.
    urls = re.findall(r'(?:src=|<link[^>]*href=)"([^"]+)"', response.content.decode())
    assert urls, "the page should load Swagger UI"
    assert all(url.startswith("/") for url in urls), urls
    for url in urls:
        assert client.get(url).status_code == 200, url


def test_schema_documents_every_api(rclient):
    response = rclient.get("/api/schema/")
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


def test_docs_page_has_a_title_a_language_and_a_way_back(rclient):
    html = rclient.get("/api/docs/").content.decode()
    assert '<html lang="en">' in html
    assert "<title>API reference · Givenness</title>" in html
    assert '<a href="/">← Givenness</a>' in html


def test_schema_describes_only_endpoints_that_exist(rclient):
    """Every documented path is routed to a view that answers every documented method."""
    from django.urls import Resolver404, resolve

    schema = yaml.safe_load(rclient.get("/api/schema/").content)
    for path, operations in schema["paths"].items():
        concrete = re.sub(r"\{(id|pk)\}", "1", path)
        concrete = re.sub(r"\{[^}]+\}", "x", concrete)
        try:
            match = resolve(concrete)
        except Resolver404:
            pytest.fail(f"{path} is documented but not routed")
        view = match.func.cls
        for method in operations:
            assert hasattr(view, method), (
                f"{method.upper()} {path}: {view.__name__} has no {method}"
            )
    # The description names no part of the app that the schema does not hold.
    assert "survey" not in schema["info"]["description"].split("Participants")[0].lower()


@pytest.mark.parametrize("url", ["/api/schema/", "/api/docs/"])
def test_schema_and_docs_are_closed_to_everyone_but_researchers_by_default(url, settings):
    assert settings.API_DOCS_PUBLIC is False
    response = Client().get(url)
    assert response.status_code == 302
    assert response["Location"] == f"/accounts/login/?next={url}"
    annotator = Client()
    annotator.force_login(AnnotatorFactory())
    response = annotator.get(url)
    assert response.status_code == 403
    assert "a researcher" in response.content.decode()
    assert "openapi" not in response.content.decode()


@pytest.mark.parametrize("url", ["/api/schema/", "/api/docs/"])
def test_api_docs_public_opens_schema_and_docs_to_everyone(url, settings):
    settings.API_DOCS_PUBLIC = True
    assert Client().get(url).status_code == 200
