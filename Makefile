# Givenness: `make run` serves the demo with a background worker, `make test` runs lint and the whole suite.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
HOST ?= 127.0.0.1
PORT ?= 8000
export DEBUG ?= 1

.PHONY: run install lock migrate seed lint format test test-parallel test-parallel-db test-browser test-deploy test-fast bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

# Exact versions from requirements.lock, re-installed only when it changes; pyproject.toml keeps
# the ranges, and `make lock` resolves them again.
$(VENV)/.installed: requirements.lock | $(BIN)/python
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r requirements.lock
	touch $@

lock: $(BIN)/python
	$(BIN)/python -m pip install --quiet pip-tools
	$(BIN)/pip-compile --quiet --extra dev --strip-extras --no-emit-index-url \
		--no-emit-find-links --output-file requirements.lock pyproject.toml

install: $(VENV)/.installed

migrate: install
	$(BIN)/python manage.py migrate --noinput

seed: migrate
	$(BIN)/python manage.py seed_demo

run: seed
	@echo ""
	@echo "Givenness is starting on http://$(HOST):$(PORT)/"
	@echo "  log-in (researchers, annotators): http://$(HOST):$(PORT)/accounts/login/"
	@echo "  annotator's monologues:           http://$(HOST):$(PORT)/annotate/ofai-tube/"
	@echo "  participant link (demo study):    http://$(HOST):$(PORT)/s/ofai-tube/"
	@echo "  survey dashboard:                 http://$(HOST):$(PORT)/survey/ofai-tube/"
	@echo "  model runs and reports:           http://$(HOST):$(PORT)/modeling/ofai-tube/"
	@echo "  admin:                            http://$(HOST):$(PORT)/admin/"
	@echo "  API documentation:                http://$(HOST):$(PORT)/api/docs/"
	@echo "  demo logins: researcher / demo-researcher, annotator1..3 / demo-annotator1..3"
	@echo "  background worker (runs, plans, imports): manage.py worker, stopped with the server"
	@echo ""
	@# The worker computes queued runs, plans and imports, and is started again whenever it
	@# stops (it outlives a lost database connection itself; this covers a crash or a kill).
	@# The traps stop the loop and its worker when the server stops.
	@( trap 'kill $$one 2>/dev/null; wait $$one 2>/dev/null; exit 0' INT TERM; \
	  while :; do \
	    $(BIN)/python manage.py worker & one=$$!; wait $$one; \
	    echo "The worker stopped (exit status $$?); starting it again in 2 s."; sleep 2; \
	  done ) & worker=$$!; \
	trap 'kill $$worker 2>/dev/null; wait $$worker 2>/dev/null' EXIT INT TERM; \
	$(BIN)/python manage.py runserver $(HOST):$(PORT)

lint: install
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/lint-imports

format: install
	$(BIN)/ruff check --fix .
	$(BIN)/ruff format .

# pytest-xdist workers for the tests that need no browser: one per CPU unless set.
WORKERS ?= auto

test: lint test-parallel test-browser test-deploy

# Every test but the browser ones, spread over the workers, each with its own test database.
test-parallel: install
	$(BIN)/python -m pytest -n $(WORKERS) -m "not browser and not deploy"

# Only those of them that reach a database (tests/conftest.py marks the others nodb): .ci/run
# runs all of them on PostgreSQL, then these again on SQLite.
test-parallel-db: install
	$(BIN)/python -m pytest -n $(WORKERS) -m "not browser and not deploy and not nodb"

# The browser tests in their own run: each worker starts its own Chromium and live server, so
# their number is fixed whatever the CPUs (the tests wait on them with fixed timeouts). Three:
# the tests spend most of their time waiting for sound and video played in real time, so that
# even three keep two CPUs below full (290 s against 367 s with two, on 2 CPUs).
BROWSER_WORKERS ?= 3

test-browser: install
	$(BIN)/python -m pytest -n $(BROWSER_WORKERS) tests/browser

# The deployment of docs/deploy.md on loopback (tests/deploy): nginx, two gunicorn instances,
# two workers and moto's S3 server on PostgreSQL (DATABASE_URL); killed mid-run, nothing lost.
test-deploy: install
	$(BIN)/python -m pytest -n 0 -m deploy -rP tests/deploy

test-fast: install
	$(BIN)/python -m pytest -m "not browser and not deploy" -x -q

bench: install
	$(BIN)/python -m modeling.engine bench

clean:
	rm -rf $(VENV) db.sqlite3 db.sqlite3-test-* media staticfiles .pytest_cache .ruff_cache
