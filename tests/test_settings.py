"""The one settings module is driven by the environment and safe by default."""

import os
import re
import runpy
import subprocess
import sys
from pathlib import Path
from unittest import mock

import pytest
from django.core.exceptions import ImproperlyConfigured
from django.db import connection

ROOT = Path(__file__).resolve().parent.parent


def environment_of(**env: str) -> dict[str, str]:
    """Return this process's environment without the suite's own settings, plus env."""
    environment = {
        k: v
        for k, v in os.environ.items()
        if k not in {"DEBUG", "SECRET_KEY", "DATABASE_URL", "DJANGO_ALLOW_ASYNC_UNSAFE"}
    }
    environment.update(env, DJANGO_SETTINGS_MODULE="config.settings")
    return environment


def run(code_or_args: list[str], **env: str) -> subprocess.CompletedProcess:
    """Run Python in a new process under environment_of(**env)."""
    return subprocess.run(
        [sys.executable, *code_or_args],
        cwd=ROOT,
        env=environment_of(**env),
        capture_output=True,
        text=True,
        timeout=120,
    )


def settings_of(**env: str) -> dict:
    """Return the values config/settings.py builds under environment_of(**env), in this process."""
    # The module only reads the environment and builds values, so evaluating it again here
    # gives what a new process would, for the cost of an exec instead of a django.setup().
    with mock.patch.dict(os.environ, environment_of(**env), clear=True):
        return runpy.run_path(str(ROOT / "config" / "settings.py"))


def refused(message: str):
    """Expect the settings to be refused with message."""
    return pytest.raises(ImproperlyConfigured, match=re.escape(message))


def test_secret_key_is_required_when_debug_is_off():
    with refused("SECRET_KEY is required when DEBUG is off"):
        settings_of()


def test_debug_defaults_to_off():
    values = settings_of(SECRET_KEY="x" * 60)
    assert values["DEBUG"] is False
    assert values["SESSION_COOKIE_SECURE"] is True


def test_debug_on_needs_no_secret_key():
    assert settings_of(DEBUG="1")["DEBUG"] is True


def test_a_prolific_token_key_that_is_no_fernet_key_is_refused():
    with refused("PROLIFIC_TOKEN_KEY must be a Fernet key"):
        settings_of(DEBUG="1", PROLIFIC_TOKEN_KEY="not-a-key")


def test_bad_boolean_is_refused():
    with refused("DEBUG must be a boolean"):
        settings_of(DEBUG="maybe")


def test_sqlite_in_the_project_folder_by_default():
    database = settings_of(DEBUG="1")["DATABASES"]["default"]
    assert database["ENGINE"] == "django.db.backends.sqlite3"
    assert str(database["NAME"]) == str(ROOT / "db.sqlite3")


# A new process evaluates the settings module with a process id of its own; no django.setup().
PRINT_TEST_DATABASE = (
    "from config import settings as s; print(s.DATABASES['default']['TEST']['NAME'])"
)


def test_each_test_process_has_its_own_sqlite_test_database():
    names = [
        settings_of(DEBUG="1", PYTEST_XDIST_WORKER=worker)["DATABASES"]["default"]["TEST"]["NAME"]
        for worker in ("gw0", "gw1")
    ]
    # The third run needs a process id of its own.
    names.append(
        run(["-c", PRINT_TEST_DATABASE], DEBUG="1", PYTEST_XDIST_WORKER="gw0").stdout.strip()
    )
    assert all(Path(name).parent == ROOT for name in names), names
    assert "-gw0-" in names[0] and "-gw1-" in names[1], names
    # Two runs in one checkout have workers of the same name, but never the same file.
    assert len(set(names)) == 3, names
    assert str(ROOT / "db.sqlite3") not in names


def test_database_url_is_honoured():
    values = settings_of(
        DEBUG="1",
        DATABASE_URL="postgres://someone@db.example:5432/givenness_prod",
    )
    database = values["DATABASES"]["default"]
    assert database["ENGINE"] == "django.db.backends.postgresql"
    assert str(database["NAME"]) == "givenness_prod"


def test_deploy_check_is_clean_with_production_settings():
    result = run(
        ["manage.py", "check", "--deploy", "--fail-level", "WARNING"],
        SECRET_KEY="a-long-random-production-secret-" + "k3y" * 20,
        ALLOWED_HOSTS="givenness.example.org",
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "no issues" in result.stdout


def test_deploy_check_is_clean_with_the_settings_of_several_hosts():
    # docs/deploy.md's .env for app hosts behind nginx, media in S3, PostgreSQL via PgBouncer.
    result = run(
        ["manage.py", "check", "--deploy", "--fail-level", "WARNING"],
        SECRET_KEY="a-long-random-production-secret-" + "k3y" * 20,
        ALLOWED_HOSTS="givenness.example.org",
        CSRF_TRUSTED_ORIGINS="https://givenness.example.org",
        CONN_MAX_AGE="60",
        TRUSTED_PROXIES="1",
        PGBOUNCER_TRANSACTION_POOLING="1",
        MEDIA_STORAGE="s3",
        AWS_STORAGE_BUCKET_NAME="givenness-media",
        AWS_S3_ENDPOINT_URL="https://s3.example.org",
        AWS_S3_REGION_NAME="eu-central-1",
        AWS_ACCESS_KEY_ID="key",
        AWS_SECRET_ACCESS_KEY="secret",
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "no issues" in result.stdout


def test_samesite_can_be_relaxed_for_framed_studies_and_is_checked():
    assert settings_of(DEBUG="1", CSRF_COOKIE_SAMESITE="None")["CSRF_COOKIE_SAMESITE"] == "None"
    assert settings_of(DEBUG="1")["CSRF_COOKIE_SAMESITE"] == "Lax"
    with refused("CSRF_COOKIE_SAMESITE must be one of Lax, Strict, None, not 'none'"):
        settings_of(DEBUG="1", CSRF_COOKIE_SAMESITE="none")


def test_sqlite_transactions_take_the_write_lock_at_once():
    database = settings_of(DEBUG="1")["DATABASES"]["default"]
    assert database["OPTIONS"]["transaction_mode"] == "IMMEDIATE"


def test_the_wsgi_application_loads_every_view_at_start_and_freezes_them():
    code = (
        "import gc, sys; import config.wsgi; "
        "print(gc.get_freeze_count() > 100_000, 'modeling.views' in sys.modules, "
        "'survey.views' in sys.modules, 'annotator.api' in sys.modules)"
    )
    result = run(["-c", code], DEBUG="1")
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["True", "True", "True", "True"]


def test_the_wsgi_application_builds_the_url_index_and_templates_at_start():
    # What the first page of every worker otherwise paid for: the home page after log-in.
    code = (
        "import config.wsgi; from django.template import engines; from django.urls import "
        "get_resolver; loader = engines['django'].engine.template_loaders[0]; "
        "print(get_resolver()._populated, 'studies/home.html' in loader.get_template_cache, "
        "'studies/objects.html' in loader.get_template_cache)"
    )
    result = run(["-c", code], DEBUG="1")
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["True", "True", "True"]


def test_gunicorn_runs_one_threaded_worker_per_cpu_unless_told_otherwise(monkeypatch):
    monkeypatch.delenv("WEB_CONCURRENCY", raising=False)
    monkeypatch.delenv("GUNICORN_THREADS", raising=False)
    monkeypatch.delenv("BACKLOG", raising=False)
    config = runpy.run_path(str(ROOT / "gunicorn.conf.py"))
    assert config["workers"] == len(os.sched_getaffinity(0))
    assert (config["worker_class"], config["threads"], config["backlog"]) == ("gthread", 4, 4096)
    monkeypatch.setenv("WEB_CONCURRENCY", "7")
    monkeypatch.setenv("GUNICORN_THREADS", "1")
    config = runpy.run_path(str(ROOT / "gunicorn.conf.py"))
    assert (config["workers"], config["worker_class"]) == (7, "sync")


def test_gunicorn_reads_its_settings_from_the_project_folder():
    result = subprocess.run(
        [sys.executable, "-m", "gunicorn", "--print-config", "config.wsgi"],
        cwd=ROOT,
        env={**os.environ, "WEB_CONCURRENCY": "3"},
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 0, result.stderr
    printed = dict(
        (part.strip() for part in line.split("=", 1)) for line in result.stdout.splitlines()
    )
    assert printed["config"] == "./gunicorn.conf.py"
    assert printed["workers"] == "3"


def protection_of(**env: str) -> dict:
    """Return the lock-out, throttle, proxy and cache settings under env."""
    s = settings_of(**env)
    return {
        "limit": s["AXES_FAILURE_LIMIT"],
        "cooloff": s["AXES_COOLOFF_TIME"].total_seconds(),
        "rates": s["REST_FRAMEWORK"]["DEFAULT_THROTTLE_RATES"],
        "proxies": s["REST_FRAMEWORK"]["NUM_PROXIES"],
        "cache": s["CACHES"]["default"]["BACKEND"],
        "backends": s["AUTHENTICATION_BACKENDS"],
    }


def test_lockout_throttles_and_proxies_have_safe_defaults():
    values = protection_of(DEBUG="1")
    assert values["limit"] == 5 and values["cooloff"] == 15 * 60
    assert values["rates"] == {
        "anon": "5/second",
        "user": "20/second",
        "participant_entry": "300/hour",
    }
    # A forged X-Forwarded-For counts for nothing unless a proxy is declared.
    assert values["proxies"] == 0
    # Shared by every app process: the database's.
    assert values["cache"] == "core.cache.ModelCache"
    assert values["backends"][0] == "axes.backends.AxesStandaloneBackend"


def test_lockout_throttles_and_proxies_follow_the_environment():
    values = protection_of(
        DEBUG="1",
        LOGIN_FAILURE_LIMIT="10",
        LOGIN_COOLOFF_MINUTES="60",
        THROTTLE_API_USER="50/second",
        THROTTLE_API_ANON="100/minute",
        THROTTLE_PARTICIPANT_ENTRY="1000/hour",
        TRUSTED_PROXIES="1",
    )
    assert values["limit"] == 10 and values["cooloff"] == 3600
    assert values["rates"] == {
        "anon": "100/minute",
        "user": "50/second",
        "participant_entry": "1000/hour",
    }
    assert values["proxies"] == 1


def test_bad_rates_and_counts_are_refused_with_the_variable_named():
    with refused(
        "THROTTLE_API_USER must be a rate such as 20/second (second, minute, hour or day), "
        "not '20 per second'"
    ):
        settings_of(DEBUG="1", THROTTLE_API_USER="20 per second")
    with refused("LOGIN_FAILURE_LIMIT must be a whole number >= 1, not '0'"):
        settings_of(DEBUG="1", LOGIN_FAILURE_LIMIT="0")
    with refused("TRUSTED_PROXIES must be a whole number >= 0, not '-1'"):
        settings_of(DEBUG="1", TRUSTED_PROXIES="-1")


def media_storage_of(**env: str) -> dict:
    """Return the media store's settings under env."""
    return settings_of(**env)["STORAGES"]["default"]


def test_the_media_storage_follows_the_environment():
    default = media_storage_of(DEBUG="1")
    assert default == {"BACKEND": "django.core.files.storage.FileSystemStorage", "OPTIONS": {}}
    storage = media_storage_of(
        DEBUG="1",
        MEDIA_STORAGE_BACKEND="django.core.files.storage.InMemoryStorage",
        MEDIA_STORAGE_OPTIONS='{"location": "x"}',
    )
    assert storage == {
        "BACKEND": "django.core.files.storage.InMemoryStorage",
        "OPTIONS": {"location": "x"},
    }


@pytest.mark.parametrize("value", ["{not json", "[1, 2]"])
def test_bad_media_storage_options_are_refused(value):
    with refused("MEDIA_STORAGE_OPTIONS must be a JSON object"):
        media_storage_of(DEBUG="1", MEDIA_STORAGE_OPTIONS=value)


def import_limits_of(**env: str) -> tuple[int, int]:
    """Return the background-import and engine-upload limits under env."""
    s = settings_of(**env)
    return s["BACKGROUND_IMPORT_BYTES"], s["ENGINE_UPLOAD_MAX_BYTES"]


def test_the_import_limits_follow_the_environment():
    assert import_limits_of(DEBUG="1") == (4194304, 104857600)
    limits = import_limits_of(
        DEBUG="1",
        BACKGROUND_IMPORT_BYTES="0",
        ENGINE_UPLOAD_MAX_BYTES="2048",
    )
    assert limits == (0, 2048)
    with refused("ENGINE_UPLOAD_MAX_BYTES must be a whole number >= 1, not '0'"):
        import_limits_of(DEBUG="1", ENGINE_UPLOAD_MAX_BYTES="0")


def test_api_docs_are_closed_unless_the_environment_opens_them():
    assert settings_of(DEBUG="1")["API_DOCS_PUBLIC"] is False
    assert settings_of(DEBUG="1", API_DOCS_PUBLIC="1")["API_DOCS_PUBLIC"] is True
    with refused("API_DOCS_PUBLIC must be a boolean"):
        settings_of(DEBUG="1", API_DOCS_PUBLIC="open")


def wsgi_get(path: str, cookie: str) -> int:
    """Return the status of a GET through the WSGI handler, which opens and closes connections."""
    from django.core.handlers.wsgi import WSGIHandler
    from django.test import RequestFactory

    environ = RequestFactory().get(path, HTTP_COOKIE=cookie).environ
    statuses = []
    b"".join(WSGIHandler()(environ, lambda status, headers: statuses.append(status)))
    return int(statuses[0].split()[0])


@pytest.mark.postgres
@pytest.mark.skipif(connection.vendor != "postgresql", reason="needs PostgreSQL")
@pytest.mark.django_db(transaction=True)
def test_a_request_after_the_servers_side_of_a_kept_connection_died_succeeds(monkeypatch):
    """A kept connection the server ended meanwhile is replaced, not reused to fail."""
    from django.test import Client

    from tests.factories import ResearcherFactory

    assert connection.settings_dict["CONN_HEALTH_CHECKS"] is True
    monkeypatch.setitem(connection.settings_dict, "CONN_MAX_AGE", 60)
    signed_in = Client()
    signed_in.force_login(ResearcherFactory())
    cookie = f"sessionid={signed_in.cookies['sessionid'].value}"

    assert wsgi_get("/", cookie) == 200
    assert connection.connection is not None, "CONN_MAX_AGE keeps the connection"
    kept = connection.connection.info.backend_pid
    killer = connection.get_new_connection(connection.get_connection_params())
    try:
        with killer.cursor() as cursor:
            cursor.execute("SELECT pg_terminate_backend(%s)", [kept])
            assert cursor.fetchone() == (True,)
    finally:
        killer.close()

    assert wsgi_get("/", cookie) == 200
    assert connection.connection.info.backend_pid != kept


def test_media_storage_s3_takes_its_bucket_from_the_environment():
    storage = media_storage_of(
        DEBUG="1",
        MEDIA_STORAGE="s3",
        AWS_STORAGE_BUCKET_NAME="givenness-media",
        AWS_S3_ENDPOINT_URL="https://s3.example.org",
        AWS_S3_REGION_NAME="eu-central-1",
        AWS_ACCESS_KEY_ID="key",
        AWS_SECRET_ACCESS_KEY="secret",
        AWS_DEFAULT_ACL="private",
    )
    assert storage["BACKEND"] == "studies.storage.S3MediaStorage"
    assert storage["OPTIONS"] == {
        "bucket_name": "givenness-media",
        "file_overwrite": False,
        "max_memory_size": 16 * 1024 * 1024,
        "default_acl": "private",
        "endpoint_url": "https://s3.example.org",
        "region_name": "eu-central-1",
        "access_key": "key",
        "secret_key": "secret",
    }


@pytest.mark.parametrize(
    ("env", "message"),
    [
        ({"MEDIA_STORAGE": "s3"}, "AWS_STORAGE_BUCKET_NAME is required when MEDIA_STORAGE=s3"),
        ({"MEDIA_STORAGE": "ftp"}, "MEDIA_STORAGE must be local or s3, not 'ftp'"),
    ],
)
def test_a_bad_media_storage_is_refused(env, message):
    with refused(message):
        media_storage_of(DEBUG="1", **env)


def server_side_cursors_off(**env: str) -> bool:
    """Return whether the database's server-side cursors are off under env."""
    return settings_of(**env)["DATABASES"]["default"]["DISABLE_SERVER_SIDE_CURSORS"]


def test_pgbouncer_transaction_pooling_turns_server_side_cursors_off():
    assert server_side_cursors_off(DEBUG="1") is False
    assert server_side_cursors_off(DEBUG="1", PGBOUNCER_TRANSACTION_POOLING="1") is True
    with refused("PGBOUNCER_TRANSACTION_POOLING must be a boolean"):
        server_side_cursors_off(DEBUG="1", PGBOUNCER_TRANSACTION_POOLING="maybe")
