"""Hold a page's first request to a URL until the test lets it go, to test what happens meanwhile."""

from collections.abc import Callable

from playwright.sync_api import Page, Request, Route


class FirstRequestHeld:
    """Hold the first request to pattern that `when` accepts; let every other one through."""

    def __init__(self, page: Page, pattern: str, when: Callable[[Request], bool] | None = None):
        self.page = page
        self.sent: list[Request] = []
        self._held: Route | None = None
        self._when = when or (lambda request: True)
        page.route(pattern, self._route)

    def _route(self, route: Route) -> None:
        if not self._when(route.request):
            route.continue_()
            return
        self.sent.append(route.request)
        if self._held is None:
            self._held = route
        else:
            route.continue_()

    def wait(self) -> None:
        """Return once the first request is held."""
        while self._held is None:
            self.page.wait_for_timeout(20)

    def release(self) -> None:
        """Let the held request go on to the server."""
        self._held.continue_()
