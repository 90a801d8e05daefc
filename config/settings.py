"""Settings for Givenness, read from environment variables (see .env.example)."""

import json
import os
import re
from datetime import timedelta
from pathlib import Path

import dj_database_url
from csp.constants import NONE, SELF
from django.core.exceptions import ImproperlyConfigured

from modeling.engine.flags import SWITCH_FALSE_TEXTS, SWITCH_TRUE_TEXTS

BASE_DIR = Path(__file__).resolve().parent.parent


def env_bool(name: str, default: bool) -> bool:
    """Read a boolean environment variable (1/0, true/false, yes/no, on/off)."""
    value = os.environ.get(name)
    if value is None or value == "":
        return default
    if value.lower() in SWITCH_TRUE_TEXTS:
        return True
    if value.lower() in SWITCH_FALSE_TEXTS:
        return False
    raise ImproperlyConfigured(f"{name} must be a boolean (1/0, true/false), not {value!r}")


def env_list(name: str, default: str) -> list[str]:
    """Read a comma-separated environment variable."""
    return [item.strip() for item in os.environ.get(name, default).split(",") if item.strip()]


def env_int(name: str, default: int, minimum: int = 0) -> int:
    """Read a whole-number environment variable of at least minimum."""
    value = os.environ.get(name) or str(default)
    if not value.isdigit() or int(value) < minimum:
        raise ImproperlyConfigured(f"{name} must be a whole number >= {minimum}, not {value!r}")
    return int(value)


def env_rate(name: str, default: str) -> str:
    """Read a throttle rate such as 20/second (per second, minute, hour or day)."""
    value = os.environ.get(name) or default
    if not re.fullmatch(r"[1-9][0-9]*/(second|minute|hour|day)", value):
        raise ImproperlyConfigured(
            f"{name} must be a rate such as 20/second (second, minute, hour or day), not {value!r}"
        )
    return value


def env_choice(name: str, default: str, choices: tuple[str, ...]) -> str:
    """Read an environment variable that must be one of choices."""
    value = os.environ.get(name) or default
    if value not in choices:
        raise ImproperlyConfigured(f"{name} must be one of {', '.join(choices)}, not {value!r}")
    return value


def env_json_object(name: str) -> dict:
    """Read an environment variable holding a JSON object; {} when unset."""
    value = os.environ.get(name) or "{}"
    try:
        parsed = json.loads(value)
    except ValueError as error:
        raise ImproperlyConfigured(f"{name} must be a JSON object: {error}") from None
    if not isinstance(parsed, dict):
        raise ImproperlyConfigured(f"{name} must be a JSON object, not {value!r}")
    return parsed


DEBUG = env_bool("DEBUG", False)

SECRET_KEY = os.environ.get("SECRET_KEY", "")
if not SECRET_KEY:
    if not DEBUG:
        raise ImproperlyConfigured(
            "SECRET_KEY is required when DEBUG is off; set SECRET_KEY, or DEBUG=1 for development."
        )
    # Only ever used with DEBUG on, so sessions survive restarts of the development server.
    SECRET_KEY = "django-insecure-development-only-key-never-used-with-debug-off"

ALLOWED_HOSTS = env_list("ALLOWED_HOSTS", "localhost,127.0.0.1,[::1]")
CSRF_TRUSTED_ORIGINS = env_list("CSRF_TRUSTED_ORIGINS", "")

INSTALLED_APPS = [
    "django.contrib.admin",
    "django.contrib.auth",
    "django.contrib.contenttypes",
    "django.contrib.sessions",
    "django.contrib.messages",
    "whitenoise.runserver_nostatic",
    "django.contrib.staticfiles",
    "rest_framework",
    "rest_framework.authtoken",
    "drf_spectacular",
    "drf_spectacular_sidecar",
    "csp",
    "axes",
    "django_tasks",
    "django_tasks_db",
    "core",
    "studies",
    "annotator",
    "survey",
    "modeling",
]

MIDDLEWARE = [
    "django.middleware.security.SecurityMiddleware",
    "whitenoise.middleware.WhiteNoiseMiddleware",
    "django.contrib.sessions.middleware.SessionMiddleware",
    "django.middleware.common.CommonMiddleware",
    "django.middleware.csrf.CsrfViewMiddleware",
    "django.contrib.auth.middleware.AuthenticationMiddleware",
    "django.contrib.messages.middleware.MessageMiddleware",
    "django.middleware.clickjacking.XFrameOptionsMiddleware",
    "csp.middleware.CSPMiddleware",
    # Last, as django-axes asks: it turns a log-in that its backend refused into the lock-out page.
    "axes.middleware.AxesMiddleware",
]

ROOT_URLCONF = "config.urls"
WSGI_APPLICATION = "config.wsgi.application"

TEMPLATES = [
    {
        "BACKEND": "django.template.backends.django.DjangoTemplates",
        "DIRS": [BASE_DIR / "templates"],
        "APP_DIRS": True,
        "OPTIONS": {
            "context_processors": [
                "django.template.context_processors.request",
                "django.contrib.auth.context_processors.auth",
                "django.contrib.messages.context_processors.messages",
                "core.context_processors.roles",
            ],
        },
    },
]

DATABASES = {
    "default": dj_database_url.parse(
        os.environ.get("DATABASE_URL") or f"sqlite:///{BASE_DIR / 'db.sqlite3'}",
        conn_max_age=int(os.environ.get("CONN_MAX_AGE", "0")),
        # A connection kept between requests may have died meanwhile (the database restarted,
        # a proxy dropped it): it is tested before a request reuses it, so no request fails.
        conn_health_checks=True,
    )
}
# Behind PgBouncer in transaction mode, consecutive transactions of one connection may reach
# different server sessions: no server-side cursor (QuerySet.iterator() declares one) may span
# them. The app keeps no other session state (docs/deploy.md).
DATABASES["default"]["DISABLE_SERVER_SIDE_CURSORS"] = env_bool(
    "PGBOUNCER_TRANSACTION_POOLING", False
)
if DATABASES["default"]["ENGINE"] == "django.db.backends.sqlite3":
    # Waiting on a lock beats failing with "database is locked" under a few concurrent writers;
    # IMMEDIATE takes the write lock when a transaction starts, so concurrent transactions queue
    # on the timeout instead of failing when a read lock cannot be upgraded.
    DATABASES["default"].setdefault("OPTIONS", {}).update(
        {"timeout": 20, "transaction_mode": "IMMEDIATE"}
    )
    # Tests get a file, not the in-memory default: the browser tests' live server answers
    # concurrent requests (a page's event log beside its form post) in threads, which share one
    # connection to an in-memory database and then fail with "SQL statements in progress".
    # One file per test process: each pytest-xdist worker (gw0, gw1, ...) its own, and two runs
    # in one checkout never share one. pytest-django deletes it at the end of the run.
    worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
    DATABASES["default"]["TEST"] = {
        "NAME": str(BASE_DIR / f"db.sqlite3-test-{worker}-{os.getpid()}")
    }

DEFAULT_AUTO_FIELD = "django.db.models.BigAutoField"

# Model runs and study plans are computed by a worker (`manage.py worker`) from a queue kept
# in the database; TASKS_BACKEND=django_tasks.backends.immediate.ImmediateBackend computes them
# in the request instead.
TASKS = {"default": {"BACKEND": os.environ.get("TASKS_BACKEND", "django_tasks_db.DatabaseBackend")}}
# A computation's process marks it alive this often (seconds); one silent for four beats is taken
# as lost with its worker, failed, and retried when it is asked for again.
COMPUTATION_HEARTBEAT_SECONDS = env_int("COMPUTATION_HEARTBEAT_SECONDS", 15, minimum=1)
# Imports from the page (a bundle, a linguistic.csv and responses.csv) larger than this many bytes
# go to the worker too, with a page that follows them; smaller ones are imported in the request.
BACKGROUND_IMPORT_BYTES = env_int("BACKGROUND_IMPORT_BYTES", 4 * 1024 * 1024)
# The largest linguistic.csv or responses.csv the import page accepts, in bytes.
ENGINE_UPLOAD_MAX_BYTES = env_int("ENGINE_UPLOAD_MAX_BYTES", 100 * 1024 * 1024, minimum=1)

# Prolific API tokens are stored encrypted with this Fernet key (44 url-safe base64 characters:
# `python -c "from cryptography.fernet import Fernet; print(Fernet.generate_key().decode())"`).
# Without it a deployment takes no token and recruits by hand as before; with DEBUG on, a key is
# derived from SECRET_KEY so that development needs none.
PROLIFIC_TOKEN_KEY = os.environ.get("PROLIFIC_TOKEN_KEY", "")
if PROLIFIC_TOKEN_KEY:
    from cryptography.fernet import Fernet

    try:
        Fernet(PROLIFIC_TOKEN_KEY)
    except ValueError:
        raise ImproperlyConfigured(
            "PROLIFIC_TOKEN_KEY must be a Fernet key: 32 bytes in url-safe base64 (44 characters)."
        ) from None
# While a Prolific study recruits, the worker reviews its submissions this often (minutes; 0: only
# when the researcher asks), so that completes are approved and lapsed places made up unattended.
PROLIFIC_REVIEW_MINUTES = env_int("PROLIFIC_REVIEW_MINUTES", 10, minimum=0)
# Where the app reaches Prolific's researcher API (the tests point it at their own server).
PROLIFIC_API_URL = os.environ.get("PROLIFIC_API_URL", "https://api.prolific.com/api/v1/")

# The throttles count requests in the cache, which every app process must share: a table of the
# database they already share (core.CacheEntry), written in one statement per set.
CACHES = {
    "default": {
        "BACKEND": "core.cache.ModelCache",
        # Room for every active client's throttle history; expired entries go first when culled.
        "OPTIONS": {"MAX_ENTRIES": 10_000},
    }
}

# No form or JSON body the app takes comes near this (the JSON APIs stop at 256 KB, see
# core/bodies.py); uploaded files are streamed to disk and do not count.
DATA_UPLOAD_MAX_MEMORY_SIZE = 1024 * 1024

AUTH_PASSWORD_VALIDATORS = [
    {"NAME": "django.contrib.auth.password_validation.UserAttributeSimilarityValidator"},
    {"NAME": "django.contrib.auth.password_validation.MinimumLengthValidator"},
    {"NAME": "django.contrib.auth.password_validation.CommonPasswordValidator"},
    {"NAME": "django.contrib.auth.password_validation.NumericPasswordValidator"},
]

LANGUAGE_CODE = "en-us"
TIME_ZONE = os.environ.get("TIME_ZONE", "UTC")
USE_I18N = True
USE_TZ = True

STATIC_URL = "static/"
STATIC_ROOT = Path(os.environ.get("STATIC_ROOT", BASE_DIR / "staticfiles"))
STATICFILES_DIRS = [BASE_DIR / "static"]
MEDIA_URL = "media/"
MEDIA_ROOT = Path(os.environ.get("MEDIA_ROOT", BASE_DIR / "media"))
# Study media go through the storage API only, so several app servers can share one store.
# MEDIA_STORAGE=s3 keeps them in an S3 bucket (AWS_* below; docs/deploy.md); local, the
# default, in MEDIA_ROOT. MEDIA_STORAGE_BACKEND and MEDIA_STORAGE_OPTIONS name any other backend.
MEDIA_STORAGE = os.environ.get("MEDIA_STORAGE") or "local"
if MEDIA_STORAGE not in {"local", "s3"}:
    raise ImproperlyConfigured(f"MEDIA_STORAGE must be local or s3, not {MEDIA_STORAGE!r}")


def s3_media_storage() -> dict:
    """Return the S3 media store's settings from the environment; the bucket is required."""
    bucket = os.environ.get("AWS_STORAGE_BUCKET_NAME")
    if not bucket:
        raise ImproperlyConfigured("AWS_STORAGE_BUCKET_NAME is required when MEDIA_STORAGE=s3")
    # No object is public: the app reads them and serves them itself (studies/storage.py). No
    # ACL is sent unless asked for: buckets without ACLs (AWS's default now) refuse any.
    # A file read from the bucket is held in memory up to 16 MB, and in a temporary file past
    # that (a recording may be 500 MB), for the length of the request only.
    options = {"bucket_name": bucket, "file_overwrite": False, "max_memory_size": 16 * 1024 * 1024}
    for option, variable in [
        ("default_acl", "AWS_DEFAULT_ACL"),
        ("endpoint_url", "AWS_S3_ENDPOINT_URL"),
        ("region_name", "AWS_S3_REGION_NAME"),
        ("access_key", "AWS_ACCESS_KEY_ID"),
        ("secret_key", "AWS_SECRET_ACCESS_KEY"),
        ("location", "AWS_LOCATION"),
    ]:
        if os.environ.get(variable):
            options[option] = os.environ[variable]
    return {"BACKEND": "studies.storage.S3MediaStorage", "OPTIONS": options}


STORAGES = {
    "default": (
        s3_media_storage()
        if MEDIA_STORAGE == "s3"
        else {
            "BACKEND": os.environ.get(
                "MEDIA_STORAGE_BACKEND", "django.core.files.storage.FileSystemStorage"
            ),
            "OPTIONS": env_json_object("MEDIA_STORAGE_OPTIONS"),
        }
    ),
    "staticfiles": {
        "BACKEND": (
            "django.contrib.staticfiles.storage.StaticFilesStorage"
            if DEBUG
            else "whitenoise.storage.CompressedManifestStaticFilesStorage"
        )
    },
}
# Tests and `make run` serve static files straight from the finders, without collectstatic.
WHITENOISE_USE_FINDERS = env_bool("WHITENOISE_USE_FINDERS", DEBUG)
WHITENOISE_MANIFEST_STRICT = False

LOGIN_URL = "login"
AUTHENTICATION_BACKENDS = [
    # First, so that a locked-out account or address is refused before its password is checked.
    # The standalone backend has no get_user: sessions (and tests' force_login) use the next one.
    "axes.backends.AxesStandaloneBackend",
    "django.contrib.auth.backends.ModelBackend",
]
LOGIN_REDIRECT_URL = "home"
LOGOUT_REDIRECT_URL = "login"

# Log-in lock-out (django-axes, its records in the database): after LOGIN_FAILURE_LIMIT failed
# log-ins for one account from one address within LOGIN_COOLOFF_MINUTES, that account's log-ins
# from that address are refused until LOGIN_COOLOFF_MINUTES have passed without another attempt.
# The pair, not the account or the address alone: otherwise anyone could lock a named person out
# from anywhere, and one address's guesses would lock out the others sharing it (README).
# `manage.py axes_reset_username NAME` (or axes_reset_ip) lifts one sooner.
AXES_FAILURE_LIMIT = env_int("LOGIN_FAILURE_LIMIT", 5, minimum=1)
AXES_COOLOFF_TIME = timedelta(minutes=env_int("LOGIN_COOLOFF_MINUTES", 15, minimum=1))
AXES_LOCKOUT_PARAMETERS = [["username", "ip_address"]]
AXES_LOCKOUT_CALLABLE = "core.lockout.lockout_response"
AXES_CLIENT_IP_CALLABLE = "core.lockout.client_address"
# No banner at every start of a process (management commands print their own output).
AXES_VERBOSE = False

REST_FRAMEWORK = {
    "DEFAULT_AUTHENTICATION_CLASSES": [
        "rest_framework.authentication.SessionAuthentication",
        "core.authentication.RoleTokenAuthentication",
    ],
    "DEFAULT_PERMISSION_CLASSES": ["rest_framework.permissions.IsAuthenticated"],
    "DEFAULT_SCHEMA_CLASS": "drf_spectacular.openapi.AutoSchema",
    "DEFAULT_RENDERER_CLASSES": ["rest_framework.renderers.JSONRenderer"],
    # The project's one JSON decoder, with its size and depth limits; every API takes JSON only.
    "DEFAULT_PARSER_CLASSES": ["core.bodies.BoundedJSONParser"],
    # A service's ValidationError or Problems is a 400, so that views call services directly.
    "EXCEPTION_HANDLER": "core.api_errors.exception_handler",
    # Per user (a robot's token is its own user) or, signed out, per address: one client's flood
    # is answered 429 while everyone else goes on. Per second, so that the history DRF keeps per
    # client stays short; robots call a few times a second, an annotator's page once per action.
    "DEFAULT_THROTTLE_CLASSES": [
        "rest_framework.throttling.AnonRateThrottle",
        "rest_framework.throttling.UserRateThrottle",
    ],
    "DEFAULT_THROTTLE_RATES": {
        "anon": env_rate("THROTTLE_API_ANON", "5/second"),
        "user": env_rate("THROTTLE_API_USER", "20/second"),
        # New participants per address (survey.throttles); a lab's shared address stays far below.
        "participant_entry": env_rate("THROTTLE_PARTICIPANT_ENTRY", "300/hour"),
    },
    # The client's address is the one the last TRUSTED_PROXIES proxies saw (X-Forwarded-For);
    # with none, REMOTE_ADDR. Read by every throttle and by the log-in lock-out alike.
    "NUM_PROXIES": env_int("TRUSTED_PROXIES", 0),
}
# The API's schema (/api/schema/) and its reference page (/api/docs/) are for researchers
# only; API_DOCS_PUBLIC=1 opens both to everyone, signed in or not.
API_DOCS_PUBLIC = env_bool("API_DOCS_PUBLIC", False)
SPECTACULAR_SETTINGS = {
    "TITLE": "Givenness API",
    "DESCRIPTION": (
        "The JSON endpoints of Givenness: the annotator's mentions, checks, submission and "
        "adjudication; the study builder's hotspot polygons; and the robots' cognitive-status "
        "engine (POST /api/engine/observe). Participants' pages post ordinary forms and are "
        "not part of this API."
    ),
    "VERSION": "1",
    "SERVE_INCLUDE_SCHEMA": False,
    # Everything is served by the app: no CDN.
    "SWAGGER_UI_DIST": "SIDECAR",
    "SWAGGER_UI_FAVICON_HREF": "SIDECAR",
    "REDOC_DIST": "SIDECAR",
    # Deep links would put a link inside each operation's expand button (a control nested in a
    # control, which screen readers cannot reach).
    "SWAGGER_UI_SETTINGS": {"deepLinking": False},
}

# Production hardening; every value can be relaxed through the environment (e.g. behind a
# TLS-terminating proxy that already redirects, or for a plain-HTTP lab intranet).
SECURE_PROXY_SSL_HEADER = ("HTTP_X_FORWARDED_PROTO", "https")
SECURE_SSL_REDIRECT = env_bool("SECURE_SSL_REDIRECT", not DEBUG)
SESSION_COOKIE_SECURE = env_bool("SESSION_COOKIE_SECURE", not DEBUG)
CSRF_COOKIE_SECURE = env_bool("CSRF_COOKIE_SECURE", not DEBUG)
SECURE_HSTS_SECONDS = int(os.environ.get("SECURE_HSTS_SECONDS", "0" if DEBUG else "31536000"))
SECURE_HSTS_INCLUDE_SUBDOMAINS = env_bool("SECURE_HSTS_INCLUDE_SUBDOMAINS", not DEBUG)
SECURE_HSTS_PRELOAD = env_bool("SECURE_HSTS_PRELOAD", not DEBUG)
# MTurk shows an ExternalQuestion in a frame of its own site: set both to None there (it needs
# HTTPS) so the browser sends the participant's cookies into the frame.
SESSION_COOKIE_SAMESITE = env_choice("SESSION_COOKIE_SAMESITE", "Lax", ("Lax", "Strict", "None"))
CSRF_COOKIE_SAMESITE = env_choice("CSRF_COOKIE_SAMESITE", "Lax", ("Lax", "Strict", "None"))
SECURE_CONTENT_TYPE_NOSNIFF = True
SECURE_REFERRER_POLICY = "same-origin"
# No page may be framed, except the participant pages by the MTurk worker sites: those set
# their own frame-ancestors and drop X-Frame-Options (survey/framing.py).
X_FRAME_OPTIONS = "DENY"
# Everything comes from this server and no page runs inline script or style: an injected
# <script> or style= attribute is inert.
CONTENT_SECURITY_POLICY = {
    "DIRECTIVES": {
        "default-src": [SELF],
        "script-src": [SELF],
        "style-src": [SELF],
        "img-src": [SELF],
        "object-src": [NONE],
        "base-uri": [NONE],
        "form-action": [SELF],
        "frame-ancestors": [NONE],
    }
}
# The commit the code runs from, recorded with every model run; empty asks git in BASE_DIR.
GIVENNESS_COMMIT = os.environ.get("GIVENNESS_COMMIT", "")

SILENCED_SYSTEM_CHECKS = env_list("SILENCED_SYSTEM_CHECKS", "")

LOGGING = {
    "version": 1,
    "disable_existing_loggers": False,
    "handlers": {"console": {"class": "logging.StreamHandler"}},
    "root": {"handlers": ["console"], "level": os.environ.get("LOG_LEVEL", "INFO")},
    "loggers": {"django.db.backends": {"level": "INFO"}},
}
