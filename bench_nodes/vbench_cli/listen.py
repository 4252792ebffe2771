"""The ``ADDR:PORT`` a live server of the run listens on (``vbench run --foxglove``): parsed,
checked free before anything starts, and a warning when it is not localhost's."""

from __future__ import annotations

import contextlib
import ipaddress
import socket

from vbench_core.errors import ConfigError


def parse_endpoint(text: str, option: str) -> tuple[str, int]:
    """``ADDR:PORT`` (an IPv6 address in brackets, ``[::1]:8765``) as (host, port).

    Raises:
        ConfigError: no port, a port outside 1..65535, or an empty address.
    """
    host, sep, port_text = text.rpartition(":")
    if not sep or not host:
        raise ConfigError(f"{option} takes ADDR:PORT (e.g. 127.0.0.1:8765), got '{text}'")
    if host.startswith("[") and host.endswith("]"):
        host = host[1:-1]
    try:
        port = int(port_text)
    except ValueError:
        raise ConfigError(
            f"{option}: port must be an integer in 1..65535, got '{port_text}'"
        ) from None
    if not 1 <= port <= 65535:
        raise ConfigError(f"{option}: port must be an integer in 1..65535, got {port}")
    return host, port


def _addresses(host: str, port: int, option: str) -> list[tuple]:
    try:
        return socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError) as exc:
        raise ConfigError(f"{option}: cannot resolve '{host}': {exc}") from None


def require_free(host: str, port: int, option: str) -> None:
    """Bind ``host:port`` once and let it go: refuses a port taken (or an address that is not
    this machine's) before any process starts.

    Raises:
        ConfigError: it cannot be bound, with the system's reason.
    """
    family, kind, proto, _, addr = _addresses(host, port, option)[0]
    with contextlib.closing(socket.socket(family, kind, proto)) as s:
        # as the server binds (a closed connection's TIME_WAIT does not hold the port)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(addr)
        except OSError as exc:
            raise ConfigError(
                f"{option}: cannot listen on {host}:{port}: {exc.strerror or exc}"
            ) from None


def is_loopback(host: str, port: int, option: str) -> bool:
    """Whether every address ``host`` resolves to is a loopback one (only this machine can
    connect)."""
    return all(
        ipaddress.ip_address(str(a[4][0]).split("%")[0]).is_loopback
        for a in _addresses(host, port, option)
    )


def network_warning(host: str, port: int, option: str) -> str | None:
    """The line to print when ``host`` is not a loopback address, else None."""
    if is_loopback(host, port, option):
        return None
    return (
        f"warning: {option} listens on {host}:{port}, not localhost only: "
        "anyone on the network can watch the run"
    )
