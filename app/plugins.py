"""Import the modules ``PSALMV_PLUGINS`` names (they register environments, for example)."""

from __future__ import annotations

import importlib

from app.settings import Settings


class PluginError(RuntimeError):
    pass


def load_plugins(settings: Settings) -> list[str]:
    loaded = []
    for name in settings.plugin_modules:
        try:
            importlib.import_module(name)
        except ImportError as exc:
            raise PluginError(f"PSALMV_PLUGINS: cannot import {name!r}: {exc}") from exc
        loaded.append(name)
    return loaded
