"""Plugin protocols and the entry-point registry."""

from rwsdk.plugins.capabilities import capabilities_of, has_capability
from rwsdk.plugins.protocols import CAPABILITIES, KINDS, PROTOCOLS, REQUIRED_METHODS, group_of
from rwsdk.plugins.registry import PluginRecord, Registry, default_registry, get_plugin, list_plugins

__all__ = [
    "CAPABILITIES",
    "KINDS",
    "PROTOCOLS",
    "REQUIRED_METHODS",
    "PluginRecord",
    "Registry",
    "capabilities_of",
    "default_registry",
    "get_plugin",
    "group_of",
    "has_capability",
    "list_plugins",
]
