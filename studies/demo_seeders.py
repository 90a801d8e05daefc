"""Each app's part of the demo: registered in the app's demo module, run by seed_demo in app order."""

from collections.abc import Callable

from django.apps import apps
from django.utils.module_loading import autodiscover_modules

Seeder = Callable[..., None]
_SEEDERS: dict[str, Seeder] = {}


def demo_seeder(seed: Seeder) -> Seeder:
    """Register an app's seed_demo(study=, stdout=), defined in its demo module."""
    _SEEDERS[seed.__module__] = seed
    return seed


def demo_seeders() -> list[Seeder]:
    """Return every app's demo seeder in the order of INSTALLED_APPS (later apps read earlier's)."""
    # Each app adds its own demo data in its demo.py, so studies imports no app above it.
    autodiscover_modules("demo")
    names = (f"{app_config.name}.demo" for app_config in apps.get_app_configs())
    return [_SEEDERS[name] for name in names if name in _SEEDERS]
