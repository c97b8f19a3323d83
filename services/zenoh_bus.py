"""The bus over Zenoh 1.x: a client session connected to the stack's router.

Also builds the router's own configuration: the supervisor is the router.
"""

from __future__ import annotations

import json
import threading
from pathlib import Path
from typing import Any

import zenoh

from toolcog.errors import ConfigError
from toolcog_services.access import Credentials
from toolcog_services.bus import (
    AliveHandler,
    Bus,
    Closeable,
    Query,
    QueryHandler,
    Reply,
    SampleHandler,
)
from toolcog_services.runtime import DEFAULT_ENDPOINT

# Error replies of our answerers carry this encoding; Zenoh's own (a timeout) do not.
SERVICE_ERROR_ENCODING = "application/x-toolcog-error"


def _check_endpoints(endpoints: list[str], what: str) -> list[str]:
    if not endpoints:
        raise ConfigError(f"{what}: at least one endpoint is needed, e.g. {DEFAULT_ENDPOINT}")
    for endpoint in endpoints:
        if not isinstance(endpoint, str) or "/" not in endpoint:
            raise ConfigError(
                f"{what}: endpoint {endpoint!r} is not of the form <proto>/<address>, "
                f"e.g. {DEFAULT_ENDPOINT}"
            )
    return endpoints


def router_config(
    listen: list[str],
    *,
    multicast_scouting: bool = False,
    dictionary: Path | None = None,
    acl: dict[str, Any] | None = None,
) -> zenoh.Config:
    """Configuration of a Zenoh router listening on ``listen``.

    ``dictionary``: a ``user:password`` file every session must authenticate against;
    ``acl``: its ``access_control`` section (see ``toolcog_services.access``).
    """
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps("router"))
    config.insert_json5("listen/endpoints", json.dumps(_check_endpoints(listen, "listen")))
    config.insert_json5("scouting/multicast/enabled", json.dumps(multicast_scouting))
    if dictionary is not None:
        config.insert_json5("transport/auth/usrpwd/dictionary_file", json.dumps(str(dictionary)))
    if acl is not None:
        config.insert_json5("access_control", json.dumps(acl))
    return config


def client_config(connect: list[str], credentials: Credentials | None = None) -> zenoh.Config:
    """Configuration of a client that reaches the stack through the router at ``connect``."""
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps("client"))
    config.insert_json5("connect/endpoints", json.dumps(_check_endpoints(connect, "connect")))
    config.insert_json5("scouting/multicast/enabled", "false")
    if credentials is not None:
        config.insert_json5("transport/auth/usrpwd", credentials.zenoh_json())
    return config


def open_session(config: zenoh.Config, what: str) -> zenoh.Session:
    """Open a session, turning Zenoh's failure (e.g. no router, port taken) into ConfigError."""
    try:
        return zenoh.open(config)
    except zenoh.ZError as error:
        text = str(error).split("  at /")[0]  # without the place in Zenoh's own sources
        raise ConfigError(f"{what}: {text}") from error


class _Declared(Closeable):
    def __init__(self, entity: object) -> None:
        self._entity = entity
        self._lock = threading.Lock()

    def close(self) -> None:
        with self._lock:
            entity, self._entity = self._entity, None
        if entity is not None:
            entity.undeclare()  # type: ignore[attr-defined]


class _ZenohQuery(Query):
    def __init__(self, query: zenoh.Query) -> None:
        self._query: zenoh.Query | None = query
        self.key = str(query.key_expr)
        self.payload = query.payload.to_bytes() if query.payload is not None else b""
        self._lock = threading.Lock()

    def _finish(self) -> zenoh.Query:
        with self._lock:
            query, self._query = self._query, None
        if query is None:
            raise RuntimeError(f"query on {self.key} was already answered")
        return query

    def reply(self, payload: bytes) -> None:
        query = self._finish()
        query.reply(query.key_expr, payload)
        query.drop()  # finalises the query: the asker stops waiting

    def reply_error(self, payload: bytes) -> None:
        query = self._finish()
        query.reply_err(payload, encoding=zenoh.Encoding(SERVICE_ERROR_ENCODING))
        query.drop()


class ZenohBus(Bus):
    """Bus over one Zenoh session (a client of the router, or the router itself)."""

    def __init__(self, session: zenoh.Session) -> None:
        self._session = session
        self._publishers: dict[str, zenoh.Publisher] = {}
        self._lock = threading.Lock()
        self._declared: list[_Declared] = []

    @classmethod
    def connect(cls, endpoints: list[str], credentials: Credentials | None = None) -> ZenohBus:
        """A client bus connected to the router at ``endpoints``, as ``credentials``' user.

        A router that authenticates refuses a session without valid credentials.
        """
        user = "without credentials" if credentials is None else f"as user {credentials.user!r}"
        what = f"cannot connect to {endpoints} {user} (no router there, or it refused the login)"
        return cls(open_session(client_config(endpoints, credentials), what))

    def _keep(self, entity: object) -> Closeable:
        declared = _Declared(entity)
        with self._lock:
            self._declared.append(declared)
        return declared

    def publish(self, key: str, payload: bytes) -> None:
        with self._lock:
            publisher = self._publishers.get(key)
            if publisher is None:
                publisher = self._session.declare_publisher(
                    key, congestion_control=zenoh.CongestionControl.BLOCK
                )
                self._publishers[key] = publisher
        publisher.put(payload)

    def subscribe(self, key: str, handler: SampleHandler) -> Closeable:
        def on_sample(sample: zenoh.Sample) -> None:
            handler(str(sample.key_expr), sample.payload.to_bytes())

        return self._keep(self._session.declare_subscriber(key, on_sample))

    def answer(self, key: str, handler: QueryHandler, *, complete: bool = False) -> Closeable:
        def on_query(query: zenoh.Query) -> None:
            handler(_ZenohQuery(query))

        return self._keep(self._session.declare_queryable(key, on_query, complete=complete))

    def query(
        self, key: str, payload: bytes, *, timeout_s: float, all_answers: bool = False
    ) -> list[Reply]:
        target = zenoh.QueryTarget.ALL if all_answers else zenoh.QueryTarget.BEST_MATCHING
        replies = self._session.get(
            key,
            payload=payload,
            timeout=timeout_s,
            target=target,
            consolidation=zenoh.ConsolidationMode.NONE,
        )
        out = []
        for reply in replies:
            if reply.ok is not None:
                sample = reply.ok
                out.append(Reply(True, sample.payload.to_bytes(), str(sample.key_expr)))
            elif reply.err is not None:
                error = reply.err
                ours = str(error.encoding) == SERVICE_ERROR_ENCODING
                out.append(Reply(False, error.payload.to_bytes(), key, transport=not ours))
        return _one_timeout(out)

    def declare_alive(self, key: str) -> Closeable:
        return self._keep(self._session.liveliness().declare_token(key))

    def alive(self, pattern: str, *, timeout_s: float = 2.0) -> list[str]:
        replies = self._session.liveliness().get(pattern, timeout=timeout_s)
        return sorted({str(r.ok.key_expr) for r in replies if r.ok is not None})

    def watch_alive(self, pattern: str, handler: AliveHandler) -> Closeable:
        def on_sample(sample: zenoh.Sample) -> None:
            handler(str(sample.key_expr), sample.kind == zenoh.SampleKind.PUT)

        subscriber = self._session.liveliness().declare_subscriber(pattern, on_sample, history=True)
        return self._keep(subscriber)

    def close(self) -> None:
        with self._lock:
            declared, self._declared = self._declared, []
            publishers, self._publishers = self._publishers, {}
        for item in declared:
            item.close()
        for publisher in publishers.values():
            publisher.undeclare()
        if not self._session.is_closed():
            self._session.close()


def _one_timeout(replies: list[Reply]) -> list[Reply]:
    """``replies`` with at most one transport timeout: through a router a query that runs
    out of time may be told so twice (by the router and by the session), under load."""
    first = next((k for k, r in enumerate(replies) if r.timed_out), None)
    return [r for k, r in enumerate(replies) if not r.timed_out or k == first]
