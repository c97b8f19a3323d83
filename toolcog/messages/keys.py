"""Key expressions of the toolcog bus, all under ``toolcog/<namespace>/…``.

Every key a service uses is built here, so no module spells a key by hand.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from toolcog.errors import ConfigError

ROOT = "toolcog"
DEFAULT_NAMESPACE = "default"
_CHUNK = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.\-]*$")


def check_chunk(value: str, what: str) -> str:
    """Return ``value`` if it is one plain key chunk (no ``/``, wildcards or ``$``)."""
    if not isinstance(value, str) or not _CHUNK.match(value):
        raise ConfigError(
            f"{what} {value!r} is not a valid key chunk: use letters, digits, '_', '-' or '.'"
        )
    return value


@dataclass(frozen=True)
class Keys:
    """The key expressions of one namespace (one running stack)."""

    namespace: str = DEFAULT_NAMESPACE

    def __post_init__(self) -> None:
        check_chunk(self.namespace, "namespace")

    @property
    def root(self) -> str:
        return f"{ROOT}/{self.namespace}"

    def alive(self, service: str, instance: str) -> str:
        """Liveliness token of one instance of ``service``."""
        return f"{self.root}/alive/{check_chunk(service, 'service')}/{check_chunk(instance, 'instance')}"

    def alive_pattern(self, service: str | None = None) -> str:
        """Pattern matching the tokens of every instance of ``service`` (or of every service)."""
        if service is None:
            return f"{self.root}/alive/*/*"
        return f"{self.root}/alive/{check_chunk(service, 'service')}/*"

    def parse_alive(self, key: str) -> tuple[str, str] | None:
        """``(service, instance)`` of a liveliness key of this namespace, else None."""
        prefix = f"{self.root}/alive/"
        if not key.startswith(prefix):
            return None
        parts = key[len(prefix) :].split("/")
        if len(parts) != 2:
            return None
        return parts[0], parts[1]

    def error(self, service: str) -> str:
        """Where ``service`` publishes the inputs it rejected, with the reason."""
        return f"{self.root}/error/{check_chunk(service, 'service')}"

    @property
    def augmentation_solve(self) -> str:
        """Queryable: a planar problem in, a plan out (answered by one live instance)."""
        return f"{self.root}/augmentation/solve"

    def augmentation_part(self, instance: str) -> str:
        """Queryable of one instance: its share of a request split across instances."""
        return f"{self.root}/augmentation/part/{check_chunk(instance, 'instance')}"

    @property
    def augmentation_plan(self) -> str:
        """Every plan the augmentation service answers is also published here."""
        return f"{self.root}/augmentation/plan"

    @property
    def augmentation_health(self) -> str:
        """Queryable answered by every live instance with its metadata."""
        return f"{self.root}/augmentation/health"
