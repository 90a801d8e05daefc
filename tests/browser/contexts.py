"""Browser contexts that close only once the live server has answered every request they made."""

import time
import warnings
from collections.abc import Iterator
from contextlib import contextmanager, suppress

from playwright.sync_api import Browser, BrowserContext
from playwright.sync_api import Error as PlaywrightError

# How long a test's end waits for the server to answer what the pages still had in flight.
SETTLE_SECONDS = 10.0
# How long no request may be in flight before the context counts as settled: a request is
# reported a moment after the page starts it.
QUIET_SECONDS = 0.2


@contextmanager
def browser_context(browser: Browser, *, timeout_ms: int, **options) -> Iterator[BrowserContext]:
    """Yield a new context; at the end, wait until the server has answered its pages, then close."""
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
        # What a page sends when it is left (the participant's last events) is sent now, while
        # the page is still there to report it, and not by the closing below.
        for page in context.pages:
            with suppress(PlaywrightError):
                page.evaluate("() => window.dispatchEvent(new PageTransitionEvent('pagehide'))")
        _settle(context, in_flight)
        context.close()


def _settle(context: BrowserContext, in_flight: set) -> None:
    """Wait until no request of the context has been unanswered for QUIET_SECONDS."""
    # Playwright's sync API delivers the page's events only while it is called.
    pump = context.pages[0] if context.pages else context.new_page()
    start = quiet_since = time.monotonic()
    while True:
        pump.wait_for_timeout(20)
        now = time.monotonic()
        if in_flight:
            quiet_since = now
        elif now - quiet_since >= QUIET_SECONDS:
            return
        if now - start > SETTLE_SECONDS:
            urls = ", ".join(sorted(request.url for request in in_flight))
            warnings.warn(f"unanswered after {SETTLE_SECONDS:.0f} s: {urls}", stacklevel=3)
            return
