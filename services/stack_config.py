"""``config/stack.yaml``: the router's endpoints and the services the supervisor runs.

Loaded strictly: an unknown key is an error that names the closest valid key.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from toolcog.config import load_model, parse_model
from toolcog.errors import ConfigError
from toolcog.messages.keys import DEFAULT_NAMESPACE, check_chunk
from toolcog_services.runtime import DEFAULT_ENDPOINT


def _chunk(value: str, what: str) -> str:
    """``value`` if it is one key chunk; ValueError (pydantic names the field) otherwise."""
    try:
        return check_chunk(value, what)
    except ConfigError as error:
        raise ValueError(str(error)) from error


class _Strict(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class ZenohConfig(_Strict):
    """The embedded router."""

    listen: list[str] = Field(
        default=[DEFAULT_ENDPOINT],
        min_length=1,
        description="Endpoints the router listens on; services connect to the first.",
    )
    multicast_scouting: bool = Field(
        default=False, description="Let peers find the router by UDP multicast."
    )


class RestartPolicy(_Strict):
    """When and how often a service that died is started again."""

    policy: Literal["always", "on-failure", "never"] = "on-failure"
    max_restarts: int = Field(default=5, ge=0, description="Restarts before giving up.")
    backoff_s: float = Field(default=0.5, gt=0, description="First delay before a restart [s].")
    backoff_max_s: float = Field(default=10.0, gt=0, description="Longest delay [s].")
    reset_after_s: float = Field(
        default=60.0,
        gt=0,
        description="Up this long, the restarts in a row (and the backoff) start again [s].",
    )


class ServiceKeys(_Strict):
    """Key expressions below ``toolcog/<namespace>/`` a service uses (for status and docs)."""

    answers: list[str] = Field(default_factory=list)
    subscribes: list[str] = Field(default_factory=list)
    publishes: list[str] = Field(default_factory=list)


class ServiceConfig(_Strict):
    """One service: how to start it and how many instances."""

    command: list[str] = Field(
        min_length=1, description="Program and arguments; 'python' means this interpreter."
    )
    instances: int = Field(default=1, ge=1, le=64)
    env: dict[str, str] = Field(default_factory=dict, description="Extra environment.")
    restart: RestartPolicy = Field(default_factory=RestartPolicy)
    keys: ServiceKeys = Field(default_factory=ServiceKeys)
    ready_timeout_s: float = Field(
        default=60.0, gt=0, description="Wait for its liveliness token after a start [s]."
    )


class AccessConfig(_Strict):
    """Authentication and access control on the router (see ``toolcog_services.access``)."""

    enabled: bool = Field(
        default=True,
        description="Sessions must log in, and each user may do what its role allows only. "
        "False: any process that reaches the router may do anything.",
    )
    users: dict[str, Literal["service", "client", "reader"]] = Field(
        default_factory=dict,
        description="Users beyond the stack's own 'service' and 'client', and their roles.",
    )

    @field_validator("users")
    @classmethod
    def _user_names(cls, value: dict[str, str]) -> dict[str, str]:
        for name in value:
            _chunk(name, "access user")
            if name in ("service", "client"):
                raise ValueError(f"user {name!r} is the stack's own; pick another name")
        return value


class SupervisorConfig(_Strict):
    stop_timeout_s: float = Field(
        default=5.0, gt=0, description="Wait after SIGTERM before SIGKILL [s]."
    )


class StackConfig(_Strict):
    """The whole stack."""

    version: Literal[1] = 1
    namespace: str = DEFAULT_NAMESPACE
    zenoh: ZenohConfig = Field(default_factory=ZenohConfig)
    access: AccessConfig = Field(default_factory=AccessConfig)
    supervisor: SupervisorConfig = Field(default_factory=SupervisorConfig)
    services: dict[str, ServiceConfig] = Field(default_factory=dict)

    @field_validator("namespace")
    @classmethod
    def _namespace_chunk(cls, value: str) -> str:
        return _chunk(value, "namespace")

    @field_validator("services")
    @classmethod
    def _service_names(cls, value: dict[str, ServiceConfig]) -> dict[str, ServiceConfig]:
        for name in value:
            _chunk(name, "service name")
        return value


def parse_stack(data: Any, source: str) -> StackConfig:
    """A StackConfig from parsed YAML; ConfigError names the file, the field and the fix."""
    return parse_model(StackConfig, data, source)


def load_stack(path: str | Path) -> StackConfig:
    """Read and validate a stack file."""
    return load_model(StackConfig, path)
