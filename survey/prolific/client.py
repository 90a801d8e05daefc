"""Prolific's researcher REST API (api.prolific.com/api/v1): each call retried, errors in words."""

import json
import logging
import time
import urllib.error
import urllib.parse
import urllib.request
from collections.abc import Callable, Iterator
from email.utils import parsedate_to_datetime
from typing import Any

from django.conf import settings
from django.utils import timezone

# Calls per request before giving up (the first and the retries), and the first pause between
# them in seconds, doubled each time; a Retry-After longer than MAX_WAIT is cut to it.
ATTEMPTS = 5
BACKOFF = 0.5
MAX_WAIT = 30.0
TIMEOUT = 30.0
# Prolific's largest page of submissions.
PAGE_SIZE = 200
# How many submissions one bulk approval names.
BULK_SIZE = 500

logger = logging.getLogger(__name__)


class ProlificError(Exception):
    """A call to Prolific that failed; its message is what the researcher is shown."""

    def __init__(self, message: str, *, status: int | None = None) -> None:
        super().__init__(message)
        self.status = status


def _detail(body: bytes) -> str:
    """Return what Prolific's error body says (its error.detail or title), or ''."""
    try:
        data = json.loads(body or b"{}")
    except ValueError:
        return ""
    error = data.get("error", data) if isinstance(data, dict) else {}
    if not isinstance(error, dict):
        return str(error)[:300]
    detail = error.get("detail") or error.get("title") or ""
    if isinstance(detail, dict | list):
        detail = json.dumps(detail)
    return str(detail)[:300]


def _plain(status: int, detail: str, what: str) -> str:
    """Return the researcher's words for Prolific's refusal of what."""
    if status == 401:
        return (
            f"Prolific refused the API token while {what}: it may have been deleted on Prolific "
            "or mistyped. Paste a new token on the survey settings page."
        )
    if status == 403:
        return f"Prolific does not let this token do this ({what}). {detail}".strip()
    if status == 404:
        return f"Prolific does not know what the app asked for while {what} (404). {detail}".strip()
    if status == 429:
        return (
            f"Prolific asked the app to slow down {ATTEMPTS} times in a row while {what}; "
            "nothing more was sent. Try again in a few minutes."
        )
    if status >= 500:
        return (
            f"Prolific's servers answered with an error (HTTP {status}) {ATTEMPTS} times while "
            f"{what}. Try again later; what was done before is kept."
        )
    return f"Prolific refused the request while {what}: {detail or f'HTTP {status}'}"


def retry_after(value: str | None) -> float | None:
    """Return the seconds a Retry-After header asks for (a number or an HTTP date), or None."""
    if not value:
        return None
    try:
        return max(0.0, float(value))
    except ValueError:
        pass
    try:
        return max(0.0, (parsedate_to_datetime(value) - timezone.now()).total_seconds())
    except (TypeError, ValueError):
        return None


class ProlificClient:
    """One researcher's access to Prolific's API, with the token they pasted."""

    def __init__(
        self,
        *,
        token: str,
        base_url: str | None = None,
        attempts: int = ATTEMPTS,
        backoff: float | None = None,
        sleep: Callable[[float], None] | None = None,
    ) -> None:
        self.token = token
        self.base_url = (base_url or settings.PROLIFIC_API_URL).rstrip("/") + "/"
        self.attempts = attempts
        self.backoff = BACKOFF if backoff is None else backoff
        self.sleep = sleep or time.sleep
        self.calls = 0

    def _url(self, path: str, params: dict[str, Any] | None = None) -> str:
        if path.startswith(("http://", "https://")):
            # A pagination link: followed only on Prolific's own host, the token never elsewhere.
            if urllib.parse.urlsplit(path).netloc != urllib.parse.urlsplit(self.base_url).netloc:
                raise ProlificError("Prolific sent a link to another site; it was not followed.")
            url = path
        else:
            url = urllib.parse.urljoin(self.base_url, path.lstrip("/"))
        if params:
            url += ("&" if "?" in url else "?") + urllib.parse.urlencode(params)
        return url

    def request(
        self,
        method: str,
        path: str,
        *,
        what: str,
        body: Any = None,
        params: dict[str, Any] | None = None,
        replay: bool = True,
    ) -> Any:
        """Call Prolific and return its JSON answer (None when empty).

        A 429 is retried after its Retry-After (Prolific did nothing); a 5xx or a lost
        connection is retried with a doubling pause only when replay says the call may be sent
        twice; at most self.attempts calls. Failures raise ProlificError in plain words.
        """
        data = None if body is None else json.dumps(body).encode()
        headers = {"Authorization": f"Token {self.token}", "Accept": "application/json"}
        if data is not None:
            headers["Content-Type"] = "application/json"
        url = self._url(path, params)
        for attempt in range(1, self.attempts + 1):
            self.calls += 1
            pause = self.backoff * 2 ** (attempt - 1)
            try:
                request = urllib.request.Request(url, data=data, headers=headers, method=method)
                with urllib.request.urlopen(request, timeout=TIMEOUT) as response:
                    raw = response.read()
                return json.loads(raw) if raw.strip() else None
            except urllib.error.HTTPError as error:
                status, raw = error.code, error.read()
                retried = status == 429 or (status >= 500 and replay)
                if not retried or attempt == self.attempts:
                    raise ProlificError(_plain(status, _detail(raw), what), status=status) from None
                if status == 429:
                    asked = retry_after(error.headers.get("Retry-After"))
                    pause = asked if asked is not None else pause
                logger.info(
                    "Prolific answered %s to %s %s; again in %.2f s", status, method, path, pause
                )
            except (urllib.error.URLError, TimeoutError, ConnectionError) as error:
                if not replay or attempt == self.attempts:
                    reason = getattr(error, "reason", error)
                    raise ProlificError(
                        f"Prolific could not be reached while {what} ({reason}). "
                        "Try again later; what was done before is kept."
                    ) from None
            except ValueError:
                raise ProlificError(f"Prolific's answer while {what} was not JSON.") from None
            self.sleep(min(pause, MAX_WAIT))
        raise AssertionError("unreachable")  # pragma: no cover

    # Studies

    def studies(self) -> list[dict]:
        """Return the researcher's studies (each with id, internal_name and status)."""
        found: list[dict] = []
        page: str | None = "studies/"
        while page:
            answer = self.request("GET", page, what="listing your Prolific studies") or {}
            found += answer.get("results", [])
            page = ((answer.get("_links") or {}).get("next") or {}).get("href")
        return found

    def study(self, study_id: str) -> dict:
        """Return the Prolific study study_id."""
        return self.request("GET", f"studies/{study_id}/", what="reading the Prolific study")

    def study_create(self, fields: dict) -> dict:
        """Create a draft (unpublished) study; never sent twice (a lost answer is looked up)."""
        return self.request(
            "POST", "studies/", body=fields, what="creating the draft study", replay=False
        )

    def study_transition(self, study_id: str, action: str) -> dict:
        """Move the study to action's state (PUBLISH, PAUSE, START, STOP)."""
        return self.request(
            "POST",
            f"studies/{study_id}/transition/",
            body={"action": action},
            what=f"asking Prolific to {action.lower()} the study",
        )

    def study_places(self, study_id: str, total: int) -> dict:
        """Set the study's total_available_places (Prolific lets a published study only grow)."""
        return self.request(
            "PATCH",
            f"studies/{study_id}/",
            body={"total_available_places": total},
            what="adding places to the study",
        )

    # Submissions

    def submissions(self, study_id: str) -> Iterator[dict]:
        """Yield every submission of the study, page after page."""
        page: str | None = f"studies/{study_id}/submissions/"
        params: dict[str, Any] | None = {"page_size": PAGE_SIZE}
        while page:
            answer = self.request("GET", page, params=params, what="listing the submissions") or {}
            yield from answer.get("results", [])
            page = ((answer.get("_links") or {}).get("next") or {}).get("href")
            params = None  # the next link carries them

    def submission(self, submission_id: str) -> dict:
        """Return one submission."""
        return self.request("GET", f"submissions/{submission_id}/", what="reading a submission")

    def submission_transition(self, submission_id: str, body: dict) -> dict:
        """Approve or reject one submission (body: action, and message and category to reject)."""
        return self.request(
            "POST",
            f"submissions/{submission_id}/transition/",
            body=body,
            what=f"sending {body['action'].lower()} for a submission",
        )

    def submission_request_return(self, submission_id: str, reasons: list[str]) -> dict:
        """Ask the participant to return their submission."""
        return self.request(
            "POST",
            f"submissions/{submission_id}/request-return/",
            body={"request_return_reasons": reasons},
            what="asking a participant to return the study",
        )

    def submissions_bulk_approve(self, study_id: str, submission_ids: list[str]) -> None:
        """Approve submissions of the study, BULK_SIZE per call."""
        for start in range(0, len(submission_ids), BULK_SIZE):
            self.request(
                "POST",
                "submissions/bulk-approve/",
                body={
                    "study_id": study_id,
                    "submission_ids": submission_ids[start : start + BULK_SIZE],
                },
                what="approving submissions",
            )

    # Bonuses

    def bonus_create(self, study_id: str, bonuses: list[tuple[str, int]]) -> dict:
        """Set up bonus payments (participant id, amount in pence or cents); returns its id."""
        lines = "\n".join(f"{pid},{amount / 100:.2f}" for pid, amount in bonuses)
        return self.request(
            "POST",
            "submissions/bonus-payments/",
            body={"study_id": study_id, "csv_bonuses": lines},
            what="setting up the bonuses",
            replay=False,
        )

    def bonus_pay(self, bonus_id: str) -> None:
        """Pay the bonus payments set up as bonus_id."""
        self.request("POST", f"bulk-bonus-payments/{bonus_id}/pay/", what="paying the bonuses")
