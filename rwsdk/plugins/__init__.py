"""Plugin protocols and the entry-point registry."""

from rwsdk.plugins.protocols import KINDS, PROTOCOLS, REQUIRED_METHODS, group_of
from rwsdk.plugins.registry import PluginRecord, Registry, default_registry, get_plugin, list_plugins

__all__ = [
    "KINDS",
    "PROTOCOLS",
    "REQUIRED_METHODS",
    "PluginRecord",
    "Registry",
    "default_registry",
    "get_plugin",
    "group_of",
    "list_plugins",
]
