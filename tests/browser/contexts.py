"""Browser contexts that close only once the live server has answered every request they made."""

import time
import warnings
from collections.abc import Iterator
from contextlib import contextmanager, suppress

from playwright.sync_api import Browser, BrowserContext
from playwright.sync_api import Error as PlaywrightError

# How long a test's end waits for the server to answer what the page still had in flight.
SETTLE_SECONDS = 10.0


@contextmanager
def browser_context(browser: Browser, *, timeout_ms: int, **options) -> Iterator[BrowserContext]:
    """Yield a new context; at the end, leave its pages, wait for every answer, then close it."""
    # A request the server is still handling when the test's database is flushed holds row
    # locks while the flush's TRUNCATE takes the tables one by one: on PostgreSQL they
    # deadlock and the flush fails, leaving the next test with this test's rows.
    context = browser.new_context(**options)
    context.set_default_timeout(timeout_ms)
    in_flight: set = set()
    context.on("request", in_flight.add)
    context.on("requestfinished", in_flight.discard)
    context.on("requestfailed", in_flight.discard)
    try:
        yield context
    finally:
        _settle(context, in_flight)
        # Leaving a page sends what it sends on pagehide (the participant's last events).
        for page in context.pages:
            # A page that is already closing has nothing more to send.
            with suppress(PlaywrightError):
                page.goto("about:blank")
        _settle(context, in_flight)
        context.close()


def _settle(context: BrowserContext, in_flight: set) -> None:
    """Wait until no request of the context is unanswered, or SETTLE_SECONDS have passed."""
    deadline = time.monotonic() + SETTLE_SECONDS
    # Playwright's sync API delivers the finished events only while it is called.
    pump = context.pages[0] if context.pages else context.new_page()
    while in_flight and time.monotonic() < deadline:
        pump.wait_for_timeout(20)
    if in_flight:
        urls = ", ".join(sorted(request.url for request in in_flight))
        warnings.warn(f"unanswered after {SETTLE_SECONDS:.0f} s: {urls}", stacklevel=3)
