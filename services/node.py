"""The event loop every service is: answers and subscriptions on a bus, health, liveliness,
and rejected input reported on ``…/error/<service>`` while the service keeps serving.

A service module declares what it answers on a :class:`ServiceNode` and calls
:func:`run_service` from its ``__main__``; the library does the work, the node the I/O.
"""

from __future__ import annotations

import argparse
import os
import socket
import sys
import threading
import time
import traceback
from collections.abc import Callable
from typing import TypeVar

from toolcog import __version__
from toolcog.errors import ToolcogError
from toolcog.messages import Keys, MessageError, decode, encode
from toolcog.messages.codec import Message
from toolcog.messages.common import ErrorReport, Health, HealthRequest
from toolcog_services.bus import Bus, Closeable, Query
from toolcog_services.runtime import credentials, endpoints, service_arguments, stop_event

M = TypeVar("M", bound=Message)


class Rejected(Exception):
    """An input the service cannot serve; ``reason`` goes back to the asker."""

    def __init__(self, reason: str, request_id: str | None = None) -> None:
        super().__init__(reason)
        self.reason = reason
        self.request_id = request_id


class ServiceNode:
    """One instance of ``service`` on ``bus``: declare answers and subscriptions, then
    :meth:`start` (health, then the liveliness token, so "alive" means "serving")."""

    def __init__(
        self,
        bus: Bus,
        keys: Keys,
        service: str,
        instance: str,
        log: Callable[[str], None] | None = None,
    ) -> None:
        self.bus, self.keys, self.service, self.instance = bus, keys, service, instance
        self._log = log or (lambda text: print(text, file=sys.stderr, flush=True))
        self._started = time.monotonic()
        self._lock = threading.Lock()
        self._handled = 0
        self._rejected = 0
        self._answers: list[str] = []
        self._publishes: list[str] = [keys.error(service)]
        self._declared: list[Closeable] = []

    # -- declarations ---------------------------------------------------------------------
    def answer(
        self,
        key: str,
        work: Callable[[bytes], bytes],
        *,
        complete: bool = True,
        threaded: bool = False,
    ) -> None:
        """Answer every query on ``key`` with ``work(payload)``; a Rejected (or any error)
        is answered and published as an ErrorReport. ``threaded``: each query is served on
        a thread of its own (for long work that must not hold up the bus's callbacks)."""

        def on_query(query: Query) -> None:
            if threaded:
                threading.Thread(
                    target=self._serve,
                    args=(query, work),
                    name=f"{self.service}-query",
                    daemon=True,
                ).start()
            else:
                self._serve(query, work)

        self._answers.append(key)
        self._declared.append(self.bus.answer(key, on_query, complete=complete))

    def subscribe(self, key: str, handler: Callable[[str, bytes], None]) -> None:
        """Call ``handler(key, payload)`` for every sample on ``key``; an error in it is
        published as an ErrorReport and the subscription goes on."""

        def on_sample(sample_key: str, payload: bytes) -> None:
            try:
                handler(sample_key, payload)
            except Rejected as error:
                self._report(sample_key, error.reason, error.request_id)
            except Exception as error:  # a bug must not end the subscription
                self._log(traceback.format_exc())
                self._report(sample_key, f"internal error: {type(error).__name__}: {error}")

        self._declared.append(self.bus.subscribe(key, on_sample))

    def publishes(self, *keys: str) -> None:
        """Name keys the service publishes on (for its Health)."""
        self._publishes += [k for k in keys if k not in self._publishes]

    def publish(self, key: str, message: Message) -> None:
        self.bus.publish(key, encode(message))

    # -- lifecycle ------------------------------------------------------------------------
    def start(self) -> None:
        self.answer(self.keys.health(self.service), self._health_answer, complete=False)
        self._declared.append(self.bus.declare_alive(self.keys.alive(self.service, self.instance)))

    def stop(self) -> None:
        for declared in reversed(self._declared):
            declared.close()
        self._declared.clear()

    # -- answers --------------------------------------------------------------------------
    @staticmethod
    def read(payload: bytes, cls: type[M]) -> M:
        """``payload`` decoded as ``cls``; Rejected with the reason when it is not one."""
        try:
            return decode(payload, cls)
        except MessageError as error:
            raise Rejected(str(error)) from error

    def health(self) -> Health:
        with self._lock:
            handled, rejected = self._handled, self._rejected
        return Health(
            service=self.service,
            instance=self.instance,
            pid=os.getpid(),
            host=socket.gethostname(),
            version=__version__,
            uptime_s=time.monotonic() - self._started,
            handled=handled,
            rejected=rejected,
            answers=list(self._answers),
            publishes=list(self._publishes),
        )

    def _health_answer(self, payload: bytes) -> bytes:
        if payload:
            self.read(payload, HealthRequest)
        return encode(self.health())

    def _serve(self, query: Query, work: Callable[[bytes], bytes]) -> None:
        try:
            answer = work(query.payload)
        except Rejected as error:
            query.reply_error(self._report(query.key, error.reason, error.request_id))
            return
        except (ToolcogError, MessageError) as error:
            query.reply_error(self._report(query.key, str(error)))
            return
        except Exception as error:  # a bug must not kill the service: answer and log it
            self._log(traceback.format_exc())
            query.reply_error(
                self._report(query.key, f"internal error: {type(error).__name__}: {error}")
            )
            return
        if not query.key.endswith("/health"):
            with self._lock:
                self._handled += 1
        query.reply(answer)

    def _report(self, key: str, reason: str, request_id: str | None = None) -> bytes:
        """Publish an ErrorReport of input on ``key``; returns its payload."""
        payload = encode(
            ErrorReport(
                service=self.service,
                instance=self.instance,
                key=key,
                reason=reason,
                request_id=request_id,
                stamp_s=time.time(),
            )
        )
        with self._lock:
            self._rejected += 1
        self._log(f"{self.service}[{self.instance}]: rejected input on {key}: {reason}")
        self.bus.publish(self.keys.error(self.service), payload)
        return payload


Build = Callable[[argparse.Namespace, ServiceNode], Callable[[], None] | None]


def run_service(
    service: str,
    description: str,
    build: Build,
    add_arguments: Callable[[argparse.ArgumentParser], None] | None = None,
    argv: list[str] | None = None,
) -> int:
    """A service process: the standard options, a Zenoh session, ``build(args, node)``
    declaring the node's answers (it may return a cleanup), serving until SIGTERM/SIGINT."""
    parser = service_arguments(description)
    if add_arguments is not None:
        add_arguments(parser)
    args = parser.parse_args(argv)
    stop = stop_event()
    from toolcog_services.zenoh_bus import ZenohBus

    try:
        keys = Keys(args.namespace)
        bus = ZenohBus.connect(endpoints(args), credentials(args))
    except (ToolcogError, ValueError) as error:
        print(f"{service}: error: {error}", file=sys.stderr)
        return 2
    node = ServiceNode(bus, keys, service, args.instance)
    cleanup: Callable[[], None] | None = None
    try:
        cleanup = build(args, node)
        node.start()
    except (ToolcogError, ValueError) as error:
        print(f"{service}: error: {error}", file=sys.stderr)
        node.stop()
        bus.close()
        return 2
    print(f"{service}[{args.instance}]: serving", file=sys.stderr, flush=True)
    try:
        while not stop.wait(0.5):
            pass
    finally:
        node.stop()
        if cleanup is not None:
            cleanup()
        bus.close()
    return 0
