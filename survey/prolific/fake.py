"""A stand-in for Prolific's researcher API on 127.0.0.1, for the tests and the benchmark.

It answers the endpoints the app calls with Prolific's shapes: studies (create a draft, read,
list, grow the places, transition), submissions (list in pages with ``_links.next``, read,
approve or reject, request a return, bulk approval) and bonus payments (set up, pay), with
Prolific's status codes and error bodies. A test makes participants join and submit, and
queues failures (a 429 with Retry-After, a 5xx) for the next calls.
"""

import itertools
import json
import re
import secrets
import threading
import time
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import UTC, datetime
from socketserver import ThreadingMixIn
from urllib.parse import parse_qs
from wsgiref.simple_server import WSGIRequestHandler, WSGIServer, make_server

# Submissions that hold one of the study's places (the others gave theirs back).
HOLDING = ("ACTIVE", "AWAITING REVIEW", "APPROVED")
REJECTION_MESSAGE_MIN = 100
REJECTION_CATEGORIES = (
    "TOO_QUICKLY",
    "TOO_SLOWLY",
    "FAILED_INSTRUCTIONS",
    "INCOMP_LONGITUDINAL",
    "FAILED_CHECK",
    "LOW_EFFORT",
    "MALINGERING",
    "NO_CODE",
    "BAD_CODE",
    "NO_DATA",
    "UNSUPP_DEVICE",
    "OTHER",
)
STUDY_REQUIRED = (
    "name",
    "description",
    "external_study_url",
    "prolific_id_option",
    "completion_codes",
    "total_available_places",
    "estimated_completion_time",
    "reward",
)


class ApiError(Exception):
    def __init__(self, status: int, detail: str, headers: list[tuple[str, str]] | None = None):
        super().__init__(detail)
        self.status = status
        self.detail = detail
        self.headers = headers or []


@dataclass
class Failure:
    status: int
    retry_after: str | None
    path: str


@dataclass
class FakeProlific:
    """Prolific's state for one researcher token, and the WSGI app serving it."""

    token: str = field(default_factory=lambda: secrets.token_urlsafe(24))
    page_size_max: int = 200
    # At most this many calls per rate_window seconds, as Prolific limits a token; 0: no limit.
    rate_limit: int = 0
    rate_window: float = 1.0
    _recent: list[float] = field(default_factory=list)
    studies: dict[str, dict] = field(default_factory=dict)
    submissions: dict[str, dict] = field(default_factory=dict)
    bonuses: dict[str, dict] = field(default_factory=dict)
    # What was asked (method, path), how often each submission was approved, failures to come.
    calls: list[tuple[str, str]] = field(default_factory=list)
    approvals: Counter = field(default_factory=Counter)
    failures: list[Failure] = field(default_factory=list)
    lock: threading.RLock = field(default_factory=threading.RLock)
    _ids: Iterator[int] = field(default_factory=lambda: itertools.count(1))

    def _id(self) -> str:
        return f"{next(self._ids):024x}"

    # What a test does on Prolific's side

    def fail(self, status: int, *, times: int = 1, retry_after: str | None = None, path: str = ""):
        """Answer the next `times` calls whose path contains path with status."""
        with self.lock:
            self.failures += [Failure(status, retry_after, path) for _ in range(times)]

    def join(self, study_id: str, participant_id: str) -> dict:
        """Let a participant take a place in the active study; return their submission."""
        with self.lock:
            study = self.studies[study_id]
            if (
                study["status"] != "ACTIVE"
                or self._taken(study_id) >= study["total_available_places"]
            ):
                raise ValueError(f"study {study_id} has no free place (status {study['status']})")
            if any(
                s["participant_id"] == participant_id and s["study_id"] == study_id
                for s in self.submissions.values()
            ):
                raise ValueError(f"{participant_id} already took part in {study_id}")
            submission = {
                "id": self._id(),
                "study_id": study_id,
                "participant_id": participant_id,
                "status": "ACTIVE",
                "started_at": _now(),
                "completed_at": None,
                "study_code": None,
                "return_requested": None,
                "is_complete": False,
            }
            self.submissions[submission["id"]] = submission
            self._settle(study)
            return submission

    def submit(self, submission_id: str, code: str) -> None:
        """The participant comes back with a completion code: awaiting review."""
        with self.lock:
            submission = self.submissions[submission_id]
            submission.update(
                status="AWAITING REVIEW", study_code=code, completed_at=_now(), is_complete=True
            )
            self._settle(self.studies[submission["study_id"]])

    def give_back(self, submission_id: str, status: str = "TIMED-OUT") -> None:
        """The participant returns the study or runs out of time: the place is free again."""
        with self.lock:
            submission = self.submissions[submission_id]
            submission["status"] = status
            self._settle(self.studies[submission["study_id"]])

    def of_study(self, study_id: str, status: str | None = None) -> list[dict]:
        """Return the study's submissions (of one status)."""
        with self.lock:
            return [
                s
                for s in self.submissions.values()
                if s["study_id"] == study_id and (status is None or s["status"] == status)
            ]

    def _taken(self, study_id: str) -> int:
        return sum(1 for s in self.of_study(study_id) if s["status"] in HOLDING)

    def _settle(self, study: dict) -> None:
        """Keep the study's places_taken and status as Prolific does."""
        taken = self._taken(study["id"])
        study["places_taken"] = taken
        study["number_of_submissions"] = len(self.of_study(study["id"]))
        if study["status"] not in ("ACTIVE", "AWAITING REVIEW"):
            return
        full = taken >= study["total_available_places"]
        active = any(s["status"] == "ACTIVE" for s in self.of_study(study["id"]))
        study["status"] = "AWAITING REVIEW" if full and not active else "ACTIVE"

    # The API

    def __call__(self, environ, start_response):
        method = environ["REQUEST_METHOD"]
        path = environ.get("PATH_INFO", "")
        query = {k: v[-1] for k, v in parse_qs(environ.get("QUERY_STRING", "")).items()}
        headers = [("Content-Type", "application/json")]
        try:
            with self.lock:
                self.calls.append((method, path))
                failure = next((f for f in self.failures if f.path in path), None)
                if failure is not None:
                    self.failures.remove(failure)
                    extra = [("Retry-After", failure.retry_after)] if failure.retry_after else []
                    raise ApiError(failure.status, "Injected failure.", extra)
                self._rate_check()
                if environ.get("HTTP_AUTHORIZATION") != f"Token {self.token}":
                    raise ApiError(401, "Invalid token.")
                body = _body(environ)
                status, answer = self._route(method, path, query, body, environ)
        except ApiError as error:
            titles = {
                400: "Bad Request",
                401: "Unauthorized",
                404: "Not Found",
                429: "Too Many Requests",
            }
            status = error.status
            answer = {
                "error": {
                    "status": status,
                    "error_code": 100000 + status,
                    "title": titles.get(status, "Server Error"),
                    "detail": error.detail,
                }
            }
            headers += error.headers
        payload = b"" if answer is None else json.dumps(answer).encode()
        start_response(f"{status} {_REASONS.get(status, 'Status')}", headers)
        return [payload]

    def _rate_check(self) -> None:
        """Refuse a call beyond rate_limit in the window with 429 and when to call again."""
        if not self.rate_limit:
            return
        now = time.monotonic()
        self._recent = [at for at in self._recent if now - at < self.rate_window]
        if len(self._recent) >= self.rate_limit:
            wait = self.rate_window - (now - self._recent[0])
            raise ApiError(
                429, "Request was throttled.", [("Retry-After", f"{max(wait, 0.01):.2f}")]
            )
        self._recent.append(now)

    def _route(self, method, path, query, body, environ):
        match = re.fullmatch(r"/api/v1/(.*?)/?", path)
        if not match:
            raise ApiError(404, "Not found.")
        parts = match.group(1).split("/")
        if parts == ["studies"]:
            if method == "GET":
                return 200, self._page(list(self.studies.values()), query, environ)
            if method == "POST":
                return 201, self._study_create(body)
        if len(parts) == 2 and parts[0] == "studies":
            study = self._study(parts[1])
            if method == "GET":
                return 200, study
            if method == "PATCH":
                return 200, self._study_update(study, body)
        if (
            len(parts) == 3
            and parts[0] == "studies"
            and parts[2] == "transition"
            and method == "POST"
        ):
            return 200, self._study_transition(self._study(parts[1]), body)
        if (
            len(parts) == 3
            and parts[0] == "studies"
            and parts[2] == "submissions"
            and method == "GET"
        ):
            self._study(parts[1])
            return 200, self._page(self.of_study(parts[1]), query, environ)
        if parts == ["submissions", "bulk-approve"] and method == "POST":
            return 200, self._bulk_approve(body)
        if parts == ["submissions", "bonus-payments"] and method == "POST":
            return 201, self._bonus_create(body)
        if len(parts) == 2 and parts[0] == "submissions" and method == "GET":
            return 200, self._submission(parts[1])
        if len(parts) == 3 and parts[0] == "submissions" and method == "POST":
            submission = self._submission(parts[1])
            if parts[2] == "transition":
                return 200, self._submission_transition(submission, body)
            if parts[2] == "request-return":
                return 200, self._request_return(submission, body)
        if (
            len(parts) == 3
            and parts[0] == "bulk-bonus-payments"
            and parts[2] == "pay"
            and method == "POST"
        ):
            return 202, self._bonus_pay(parts[1])
        raise ApiError(405 if parts[0] in ("studies", "submissions") else 404, "Not found.")

    def _page(self, rows: list[dict], query: dict, environ) -> dict:
        try:
            page = int(query.get("page", 1))
            size = min(int(query.get("page_size", 20)), self.page_size_max)
        except ValueError:
            raise ApiError(400, "page and page_size must be whole numbers.") from None
        if page < 1 or size < 1:
            raise ApiError(404, "Invalid page.")
        start = (page - 1) * size
        if start and start >= len(rows):
            raise ApiError(404, "Invalid page.")
        base = f"http://{environ['HTTP_HOST']}{environ['PATH_INFO']}"

        def link(n: int | None) -> dict:
            return {
                "href": None if n is None else f"{base}?page={n}&page_size={size}",
                "title": "Page",
            }

        last = max(1, -(-len(rows) // size))
        return {
            "results": [dict(row) for row in rows[start : start + size]],
            "_links": {
                "self": link(page),
                "next": link(page + 1 if page < last else None),
                "previous": link(page - 1 if page > 1 else None),
                "last": link(last),
            },
            "meta": {"count": len(rows)},
        }

    def _study(self, study_id: str) -> dict:
        if study_id not in self.studies:
            raise ApiError(404, "Study not found.")
        return self.studies[study_id]

    def _study_create(self, body: dict) -> dict:
        missing = [name for name in STUDY_REQUIRED if body.get(name) in (None, "", [])]
        if missing:
            raise ApiError(400, {name: ["This field is required."] for name in missing})
        for name in ("total_available_places", "estimated_completion_time", "reward"):
            if not isinstance(body[name], int) or body[name] < 1:
                raise ApiError(400, {name: ["Ensure this value is a whole number of at least 1."]})
        for code in body["completion_codes"]:
            if not code.get("code") or not code.get("code_type") or not code.get("actions"):
                raise ApiError(
                    400, {"completion_codes": ["Each needs code, code_type and actions."]}
                )
        study = {
            **{name: body[name] for name in STUDY_REQUIRED},
            "id": self._id(),
            "internal_name": body.get("internal_name", ""),
            "device_compatibility": body.get("device_compatibility", []),
            "status": "UNPUBLISHED",
            "places_taken": 0,
            "number_of_submissions": 0,
            "date_created": _now(),
            "published_at": None,
        }
        self.studies[study["id"]] = study
        return study

    def _study_update(self, study: dict, body: dict) -> dict:
        places = body.get("total_available_places")
        if places is not None:
            if not isinstance(places, int) or places < 1:
                raise ApiError(400, {"total_available_places": ["A whole number of at least 1."]})
            if study["status"] != "UNPUBLISHED" and places < study["total_available_places"]:
                raise ApiError(400, "The places of a published study can only be increased.")
            study["total_available_places"] = places
            self._settle(study)
        return study

    def _study_transition(self, study: dict, body: dict) -> dict:
        action = body.get("action")
        allowed = {
            "PUBLISH": ("UNPUBLISHED",),
            "PAUSE": ("ACTIVE",),
            "START": ("PAUSED",),
            "STOP": ("ACTIVE", "PAUSED", "AWAITING REVIEW"),
        }
        if action not in allowed:
            raise ApiError(400, f"Unknown action {action!r}.")
        if study["status"] not in allowed[action]:
            raise ApiError(400, f"A study in status {study['status']} cannot {action.lower()}.")
        study["status"] = {"PUBLISH": "ACTIVE", "PAUSE": "PAUSED", "START": "ACTIVE"}.get(
            action, "COMPLETED"
        )
        if action == "PUBLISH":
            study["published_at"] = _now()
        self._settle(study)
        return study

    def _submission(self, submission_id: str) -> dict:
        if submission_id not in self.submissions:
            raise ApiError(404, "Submission not found.")
        return self.submissions[submission_id]

    def _approve(self, submission: dict) -> None:
        submission["status"] = "APPROVED"
        self.approvals[submission["id"]] += 1

    def _submission_transition(self, submission: dict, body: dict) -> dict:
        action = body.get("action")
        if action not in ("APPROVE", "REJECT"):
            raise ApiError(400, f"Unknown action {action!r}.")
        if submission["status"] != "AWAITING REVIEW":
            raise ApiError(
                400, f"A submission in status {submission['status']} cannot be reviewed."
            )
        if action == "APPROVE":
            self._approve(submission)
        else:
            if len(body.get("message") or "") < REJECTION_MESSAGE_MIN:
                raise ApiError(400, {"message": [f"At least {REJECTION_MESSAGE_MIN} characters."]})
            if body.get("rejection_category") not in REJECTION_CATEGORIES:
                raise ApiError(400, {"rejection_category": ["Not a known category."]})
            submission["status"] = "REJECTED"
        self._settle(self.studies[submission["study_id"]])
        return submission

    def _request_return(self, submission: dict, body: dict) -> dict:
        reasons = body.get("request_return_reasons")
        if not reasons or not all(isinstance(r, str) and r for r in reasons):
            raise ApiError(400, {"request_return_reasons": ["At least one reason."]})
        if submission["status"] not in ("ACTIVE", "AWAITING REVIEW"):
            raise ApiError(
                400, f"A submission in status {submission['status']} cannot be returned."
            )
        submission["return_requested"] = _now()
        return submission

    def _bulk_approve(self, body: dict) -> str:
        study = self._study(body.get("study_id") or "")
        ids = body.get("submission_ids") or []
        if not ids:
            raise ApiError(400, {"submission_ids": ["This field is required."]})
        chosen = [self.submissions.get(i) for i in ids]
        if any(s is None or s["study_id"] != study["id"] for s in chosen):
            raise ApiError(400, "A submission id is not of this study.")
        if any(s["status"] != "AWAITING REVIEW" for s in chosen):
            raise ApiError(400, "Only submissions awaiting review can be approved.")
        for submission in chosen:
            self._approve(submission)
        self._settle(study)
        return "The request to bulk approve has been made successfully."

    def _bonus_create(self, body: dict) -> dict:
        study = self._study(body.get("study_id") or "")
        rows = []
        for line in (body.get("csv_bonuses") or "").strip().splitlines():
            pid, _, amount = line.partition(",")
            known = any(s["participant_id"] == pid for s in self.of_study(study["id"]))
            try:
                pence = round(float(amount) * 100)
            except ValueError:
                pence = 0
            if not known or pence < 1:
                raise ApiError(400, f"Invalid bonus line {line!r}.")
            rows.append((pid, pence))
        if not rows:
            raise ApiError(400, {"csv_bonuses": ["This field is required."]})
        bonus = {
            "id": self._id(),
            "study": study["id"],
            "amount": sum(p for _, p in rows),
            "fees": round(sum(p for _, p in rows) * 0.33),
            "total_amount": round(sum(p for _, p in rows) * 1.33),
            "rows": rows,
            "paid": False,
        }
        self.bonuses[bonus["id"]] = bonus
        return {k: v for k, v in bonus.items() if k not in ("rows", "paid")}

    def _bonus_pay(self, bonus_id: str) -> None:
        bonus = self.bonuses.get(bonus_id)
        if bonus is None:
            raise ApiError(404, "Bonus payment not found.")
        if bonus["paid"]:
            raise ApiError(400, "These bonuses have already been paid.")
        bonus["paid"] = True
        return None

    def paid_bonuses(self) -> Counter:
        """Return per participant id the bonus paid to them, in pence."""
        paid: Counter = Counter()
        for bonus in self.bonuses.values():
            if bonus["paid"]:
                for pid, pence in bonus["rows"]:
                    paid[pid] += pence
        return paid


_REASONS = {
    200: "OK",
    201: "Created",
    202: "Accepted",
    204: "No Content",
    400: "Bad Request",
    401: "Unauthorized",
    404: "Not Found",
    405: "Method Not Allowed",
    429: "Too Many Requests",
    500: "Internal Server Error",
    502: "Bad Gateway",
    503: "Service Unavailable",
}


def _now() -> str:
    return datetime.now(UTC).isoformat()


def _body(environ) -> dict:
    length = int(environ.get("CONTENT_LENGTH") or 0)
    if not length:
        return {}
    try:
        body = json.loads(environ["wsgi.input"].read(length))
    except ValueError:
        raise ApiError(400, "The body is not JSON.") from None
    if not isinstance(body, dict):
        raise ApiError(400, "The body must be a JSON object.")
    return body


class _ThreadingServer(ThreadingMixIn, WSGIServer):
    daemon_threads = True


class _QuietHandler(WSGIRequestHandler):
    def log_message(self, format, *args):
        pass


@contextmanager
def fake_prolific_serving(fake: FakeProlific | None = None) -> Iterator[tuple[FakeProlific, str]]:
    """Serve fake (a new one by default) on 127.0.0.1; yield it and its API's base URL."""
    fake = fake or FakeProlific()
    server = make_server(
        "127.0.0.1", 0, fake, server_class=_ThreadingServer, handler_class=_QuietHandler
    )
    thread = threading.Thread(target=server.serve_forever, name="fake-prolific", daemon=True)
    thread.start()
    try:
        yield fake, f"http://127.0.0.1:{server.server_port}/api/v1/"
    finally:
        server.shutdown()
        server.server_close()
