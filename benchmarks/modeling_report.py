"""Benchmark of the path from "Train and evaluate" to the finished report, paper-size study.

Usage: .venv/bin/python benchmarks/modeling_report.py [--repeat 5] [--demo]
[--database-url URL]. A simulated study of the paper's size (4 monologues x 4 utterances, 8
objects, 158 participants) is imported into a fresh database (PostgreSQL, else SQLite), or
with --demo the demo study is loaded (the same size, with three annotators' submissions, whose
agreement each run computes too); gunicorn serves it on 127.0.0.1. Each repeat logs in once,
then times POST (a new seed, so the run is computed, not reused) + the redirect to the report
page + its first three figures (SVG), as a browser fetches them.
"""

import argparse
import http.client
import re
import sys
import time
from http.cookies import SimpleCookie
from pathlib import Path
from urllib.parse import urlencode

sys.path.insert(0, str(Path(__file__).resolve().parent))

from modeling_server import PASSWORD, prepare
from serving import DEPLOYED_WORKERS, fresh_database, gunicorn, percentile


class Browser:
    def __init__(self, port: int):
        self.connection = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
        self.cookies: dict[str, str] = {}

    def request(self, method: str, path: str, form: dict | None = None) -> tuple[int, dict, bytes]:
        headers = {"Cookie": "; ".join(f"{k}={v}" for k, v in self.cookies.items())}
        body = None
        if form is not None:
            body = urlencode(form)
            headers["Content-Type"] = "application/x-www-form-urlencoded"
            headers["Referer"] = f"http://127.0.0.1{path}"
        self.connection.request(method, path, body=body, headers=headers)
        response = self.connection.getresponse()
        data = response.read()
        for header in response.headers.get_all("Set-Cookie") or []:
            for key, morsel in SimpleCookie(header).items():
                self.cookies[key] = morsel.value
        return response.status, dict(response.headers), data

    def csrf(self, path: str) -> str:
        status, headers, page = self.request("GET", path)
        assert status == 200, (path, status, headers.get("Location"))
        return re.search(rb'name="csrfmiddlewaretoken" value="([^"]+)"', page).group(1).decode()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--demo", action="store_true", help="the demo study, with annotators")
    parser.add_argument("--database-url")
    args = parser.parse_args()
    env, facts = prepare(
        n_objects=8,
        database_url=args.database_url or fresh_database("givenness_modeling_report_bench"),
        demo=args.demo,
    )
    slug = facts["slug"]
    times, first_view = [], []
    with gunicorn(env, workers=DEPLOYED_WORKERS) as port:
        browser = Browser(port)
        token = browser.csrf("/accounts/login/")
        status, _, _ = browser.request(
            "POST",
            "/accounts/login/",
            {"username": "bench", "password": PASSWORD, "csrfmiddlewaretoken": token},
        )
        assert status == 302, status
        for seed in range(1, args.repeat + 1):
            token = browser.csrf(f"/modeling/{slug}/")
            form = {
                "alpha": "0", "fsm": "W", "q1_only": "in_focus", "source": "gold",
                "seed": str(seed), "bootstrap": "1000", "csrfmiddlewaretoken": token,
            }  # fmt: skip
            started = time.perf_counter()
            status, headers, _ = browser.request("POST", f"/modeling/{slug}/runs/", form)
            assert status == 302, status
            status, _, page = browser.request("GET", headers["Location"])
            assert status == 200 and b"accuracy-table" in page
            first_view.append(time.perf_counter() - started)
            for name in ("accuracy", "comparisons", "table"):
                status, _, _ = browser.request("GET", f"{headers['Location']}figures/{name}.svg")
                assert status == 200
            times.append(time.perf_counter() - started)
    ms = [1000 * t for t in times]
    first = [1000 * t for t in first_view]
    study = "demo study, 3 annotators" if args.demo else "simulated paper-size study"
    print(f"click to report, {study} (bootstrap 1000), {len(ms)} runs:")
    print(
        f"  POST + report page:          median {percentile(first, 50):.0f} ms, max {max(first):.0f} ms"
    )
    print(
        f"  ... + first three figures:   median {percentile(ms, 50):.0f} ms, max {max(ms):.0f} ms"
    )


if __name__ == "__main__":
    main()
