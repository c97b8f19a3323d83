"""Whether the router can listen where it is told, checked before ``toolcog up`` starts it.

A port in use or an address this machine does not have is then one line (ConfigError) and
nothing is started. The check binds a socket and closes it at once, so a port taken in the
moment between the check and the router's own bind still fails in the router, as before.
"""

from __future__ import annotations

import socket

from toolcog.errors import ConfigError

_KINDS = {"tcp": socket.SOCK_STREAM, "udp": socket.SOCK_DGRAM}


def host_and_port(endpoint: str) -> tuple[str, str, int] | None:
    """(protocol, host, port) of a ``tcp/…`` or ``udp/…`` endpoint; None for other protocols.

    ``tcp/127.0.0.1:7447``, ``tcp/[::1]:7447``, and Zenoh's ``#`` options after the address.
    """
    protocol, _, address = endpoint.partition("/")
    if protocol not in _KINDS:
        return None
    address = address.split("#", 1)[0].split("?", 1)[0]
    host, _, port = address.rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ConfigError(f"--listen {endpoint}: expected {protocol}/HOST:PORT with a port 1-65535")
    return protocol, host.strip("[]"), int(port)


def check_listen(endpoints: list[str]) -> None:
    """Raise ConfigError (one line) for the first endpoint this machine cannot listen on."""
    for endpoint in endpoints:
        parsed = host_and_port(endpoint)
        if parsed is None:
            continue
        protocol, host, port = parsed
        try:
            infos = socket.getaddrinfo(host, port, type=_KINDS[protocol])
            with socket.socket(infos[0][0], _KINDS[protocol]) as probe:
                probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as the router does
                probe.bind(infos[0][4])
        except OSError as error:
            reason = error.strerror or str(error)
            raise ConfigError(f"cannot listen on {endpoint}: {reason}") from None
