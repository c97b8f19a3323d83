"""Who may do what on the stack's bus: credentials and the router's access control.

The supervisor's router authenticates every session by user name and password (Zenoh's
``usrpwd``) and applies Zenoh's access control to what each user sends and receives, by
role, inside the stack's namespace ``toolcog/<namespace>/``; everything else is denied:

- ``service``: the stack's own processes (and remote workers): everything.
- ``client``: ask the request keys (``augmentation/solve``, every ``*/health``, and what a
  task coordinator asks: the scene, perception, the full-robot augmentation, the executor's
  actions and the sim's truth), subscribe to any key, see liveliness; never publish, answer a
  query or declare a token. The robot's joint commands (``sim/robot/*``) and another
  instance's share of a request are the stack's own: only its services send them.
- ``reader``: subscribe to any key and see liveliness only.

``prepare_access`` writes one credentials file per user (``<user>.json``, mode 0600) and the
router's password dictionary into a folder of the run directory. Passwords are made once
and kept while the files exist, so a remote worker's copy stays valid across restarts.
"""

from __future__ import annotations

import json
import os
import secrets
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from toolcog.errors import ConfigError
from toolcog.messages.keys import check_chunk

Role = Literal["service", "client", "reader"]
ROLES: tuple[Role, ...] = ("service", "client", "reader")
# Users every stack has: its processes, and the local commands (toolcog plan, status).
STACK_USERS: dict[str, Role] = {"service": "service", "client": "client"}

ALL_MESSAGES = [
    "put",
    "delete",
    "declare_subscriber",
    "query",
    "reply",
    "declare_queryable",
    "liveliness_token",
    "liveliness_query",
    "declare_liveliness_subscriber",
]
# What the router may pass on to a reading user: samples, replies and the declarations that
# tell it what exists. Never a query: a reading user answers none.
RECEIVED = [m for m in ALL_MESSAGES if m not in ("query", "liveliness_query")]
READ = ["declare_subscriber", "liveliness_query", "declare_liveliness_subscriber"]
# The keys a client may ask, below toolcog/<namespace>/.
REQUEST_KEYS = [
    "augmentation/solve",
    "*/health",
    "augmentation/robot/solve",
    "augmentation/robot/hand",
    "augmentation/robot/replan",
    "perception/table",
    "perception/object",
    "perception/rack",
    "executor/do",
    "sim/scene",
    "sim/truth",
]


def access_folder(run_dir: Path) -> Path:
    """Where a stack keeps its credentials and the router's ACL, in its run directory."""
    return run_dir / "access"


def credentials_file(folder: Path, user: str) -> Path:
    """Where ``prepare_access`` keeps ``user``'s credentials in ``folder``."""
    return folder / f"{user}.json"


@dataclass(frozen=True)
class Credentials:
    """A user name and password for the router's ``usrpwd`` authentication."""

    user: str
    password: str

    def zenoh_json(self) -> str:
        """The value of ``transport/auth/usrpwd`` in a client's Zenoh configuration."""
        return json.dumps({"user": self.user, "password": self.password})


@dataclass(frozen=True)
class AccessFiles:
    """What ``prepare_access`` wrote: the router's dictionary and each user's credentials."""

    folder: Path
    dictionary: Path
    acl: dict[str, Any]

    def credentials_path(self, user: str) -> Path:
        return credentials_file(self.folder, user)


def read_credentials(path: str | Path) -> Credentials:
    """Credentials from a JSON file ``{"user": …, "password": …}``; ConfigError if unusable."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError) as error:
        raise ConfigError(f"cannot read credentials {path}: {error}") from error
    if not (
        isinstance(data, dict)
        and set(data) == {"user", "password"}
        and all(isinstance(v, str) and v for v in data.values())
    ):
        raise ConfigError(f"credentials {path}: expected {{'user': …, 'password': …}}, non-empty")
    if ":" in data["user"]:
        raise ConfigError(f"credentials {path}: a user name may not hold ':'")
    return Credentials(data["user"], data["password"])


def _write_private(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` readable by its owner only, replacing it atomically."""
    tmp = path.with_name(f".{path.name}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "w") as file:
        file.write(text)
    os.replace(tmp, path)


def _kept_or_new(path: Path, user: str) -> Credentials:
    if path.exists():
        try:
            kept = read_credentials(path)
        except ConfigError:
            kept = None
        if kept is not None and kept.user == user and path.stat().st_mode & 0o077 == 0:
            return kept
    made = Credentials(user, secrets.token_urlsafe(24))
    _write_private(path, json.dumps({"user": made.user, "password": made.password}) + "\n")
    return made


def prepare_access(folder: Path, namespace: str, users: dict[str, Role]) -> AccessFiles:
    """Credentials for ``users`` (kept if present), the router's dictionary and ACL."""
    folder.mkdir(mode=0o700, parents=True, exist_ok=True)
    os.chmod(folder, 0o700)
    made = {user: _kept_or_new(credentials_file(folder, user), user) for user in users}
    dictionary = folder / "passwords"
    _write_private(dictionary, "".join(f"{c.user}:{c.password}\n" for c in made.values()))
    acl = acl_config(namespace, users)
    (folder / "acl.json").write_text(json.dumps(acl, indent=1) + "\n")
    return AccessFiles(folder, dictionary, acl)


def acl_config(namespace: str, users: dict[str, Role]) -> dict[str, Any]:
    """The router's ``access_control`` section: each user's role, all else denied."""
    root = f"toolcog/{check_chunk(namespace, 'namespace')}"

    def rule(rule_id: str, flow: str, messages: list[str], keys: list[str]) -> dict[str, Any]:
        return {
            "id": rule_id,
            "permission": "allow",
            "flows": [flow],
            "messages": messages,
            "key_exprs": [f"{root}/{key}" for key in keys],
        }

    rules = [
        rule("stack-in", "ingress", ALL_MESSAGES, ["**"]),
        rule("stack-out", "egress", ALL_MESSAGES, ["**"]),
        rule("ask", "ingress", ["query"], REQUEST_KEYS),
        rule("read", "ingress", READ, ["**"]),
        rule("receive", "egress", RECEIVED, ["**"]),
    ]
    grants: dict[Role, list[str]] = {
        "service": ["stack-in", "stack-out"],
        "client": ["ask", "read", "receive"],
        "reader": ["read", "receive"],
    }
    roles = [role for role in ROLES if role in users.values()]
    return {
        "enabled": True,
        "default_permission": "deny",
        "rules": rules,
        "subjects": [
            {"id": role, "usernames": sorted(u for u, r in users.items() if r == role)}
            for role in roles
        ],
        "policies": [{"id": role, "rules": grants[role], "subjects": [role]} for role in roles],
    }
