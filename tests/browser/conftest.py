"""Playwright fixtures: Debian's Chromium against pytest-django's live server."""

import os
import shutil
import warnings

import pytest

from tests.browser.contexts import browser_context

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]


def chromium_path() -> str | None:
    """Return the Chromium executable to drive (CHROMIUM overrides the search)."""
    return (
        os.environ.get("CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")
    )


def pytest_collection_modifyitems(config, items):
    """Mark browser tests, and skip them loudly when no Chromium is installed (fail on CI)."""
    browser_items = [item for item in items if "tests/browser" in str(item.fspath)]
    for item in browser_items:
        item.add_marker(pytest.mark.browser)
    if browser_items and chromium_path() is None:
        message = (
            "Chromium was not found: browser tests are skipped. "
            "Install it with `apt-get install chromium` (the CI script does)."
        )
        if os.environ.get("CI"):
            raise pytest.UsageError(f"CI is set and {message}")
        warnings.warn(message, stacklevel=1)
        for item in browser_items:
            item.add_marker(pytest.mark.skip(reason=message))


@pytest.fixture(scope="session")
def browser():
    """Start one headless Chromium for the session."""
    # Playwright's sync API runs an event loop in this thread; the ORM calls that tests make
    # between page actions are still synchronous and safe.
    os.environ.setdefault("DJANGO_ALLOW_ASYNC_UNSAFE", "true")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium_path(), args=CHROMIUM_FLAGS)
        yield browser
        browser.close()


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "strict_csp: the page enforces the app's Content-Security-Policy (tests/browser)"
    )


def _desktop_page(request, browser, live_server, **options):
    """Yield a page of a fresh 1280 x 900 context (own cookies) on the live server."""
    # Playwright's wait_for_function polls by evaluating its expression inside the page, which
    # script-src 'self' forbids; tests marked strict_csp keep the policy (and wait otherwise).
    strict = request.node.get_closest_marker("strict_csp") is not None
    with browser_context(
        browser,
        timeout_ms=10_000,
        base_url=live_server.url,
        viewport={"width": 1280, "height": 900},
        bypass_csp=not strict,
        **options,
    ) as context:
        yield context.new_page()


@pytest.fixture
def page(request, browser, live_server):
    """Open a fresh browser context (own cookies) on the live server."""
    yield from _desktop_page(request, browser, live_server)


@pytest.fixture
def login(page):
    """Log a user in through the login form."""

    def _login(username: str, password: str = "pw-for-tests"):
        page.goto("/accounts/login/")
        page.fill("#id_username", username)
        page.fill("#id_password", password)
        page.click("button[type=submit]")
        page.wait_for_url(lambda url: "/accounts/login/" not in url)
        return page

    return _login


# Chromium's fake microphone (a beeping tone) granted without a prompt, for MediaRecorder.
RECORDING_FLAGS = ["--use-fake-device-for-media-stream", "--use-fake-ui-for-media-stream"]


@pytest.fixture(scope="session")
def recording_browser(browser):
    """Start a second headless Chromium, from the same Playwright, whose microphone is fake."""
    recording = browser.browser_type.launch(
        executable_path=chromium_path(), args=[*CHROMIUM_FLAGS, *RECORDING_FLAGS]
    )
    yield recording
    recording.close()


@pytest.fixture
def recording_page(request, recording_browser, live_server):
    """Open a page that may record from the fake microphone, under the app's own CSP."""
    yield from _desktop_page(request, recording_browser, live_server, permissions=["microphone"])
