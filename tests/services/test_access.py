"""Credentials files and the router's access-control rules, without a router."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import pytest

from toolcog.errors import ConfigError
from toolcog_services.access import STACK_USERS, acl_config, prepare_access, read_credentials


def mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_credentials_are_private_and_kept_across_starts(tmp_path: Path) -> None:
    folder = tmp_path / "access"
    users = {**STACK_USERS, "viewer": "reader"}
    files = prepare_access(folder, "lab", users)  # type: ignore[arg-type]
    made = {u: read_credentials(files.credentials_path(u)) for u in users}
    assert mode(folder) == 0o700
    assert all(mode(files.credentials_path(u)) == 0o600 for u in users)
    assert mode(files.dictionary) == 0o600
    assert files.dictionary.read_text().splitlines() == [
        f"{c.user}:{c.password}" for c in made.values()
    ]
    assert len({c.password for c in made.values()}) == 3 and all(
        len(c.password) >= 32 for c in made.values()
    )
    again = prepare_access(folder, "lab", users)  # type: ignore[arg-type]
    assert {u: read_credentials(again.credentials_path(u)) for u in users} == made
    # a file others could read is no secret any more: replaced, with a new password
    os.chmod(files.credentials_path("client"), 0o644)
    third = prepare_access(folder, "lab", users)  # type: ignore[arg-type]
    assert read_credentials(third.credentials_path("client")) != made["client"]
    assert mode(third.credentials_path("client")) == 0o600


def test_each_role_gets_its_rules_inside_the_namespace_and_all_else_is_denied() -> None:
    acl = acl_config("lab", {"service": "service", "client": "client", "v": "reader"})
    assert acl["enabled"] and acl["default_permission"] == "deny"
    rules = {r["id"]: r for r in acl["rules"]}
    assert all(k.startswith("toolcog/lab/") for r in rules.values() for k in r["key_exprs"])
    policies = {p["id"]: set(p["rules"]) for p in acl["policies"]}
    subjects = {s["id"]: s["usernames"] for s in acl["subjects"]}
    assert subjects == {"service": ["service"], "client": ["client"], "reader": ["v"]}

    def allowed(role: str, flow: str) -> set[str]:
        return {
            m for r in policies[role] if flow in rules[r]["flows"] for m in rules[r]["messages"]
        }

    writes = {"put", "reply", "declare_queryable", "liveliness_token"}
    assert writes <= allowed("service", "ingress")
    assert not writes & allowed("client", "ingress")
    assert not writes & allowed("reader", "ingress")
    assert "query" in allowed("client", "ingress") and "query" not in allowed("reader", "ingress")
    assert "query" not in allowed("client", "egress")  # a client is never asked
    asking = [rules[r] for r in policies["client"] if "query" in rules[r]["messages"]]
    asked = {k for rule in asking if "ingress" in rule["flows"] for k in rule["key_exprs"]}
    assert {"toolcog/lab/augmentation/solve", "toolcog/lab/*/health"} <= asked
    assert "toolcog/lab/executor/do" in asked  # a coordinator asks for actions ...
    # ... but never streams joint commands or asks another instance's share itself
    assert not any(
        k.startswith(("toolcog/lab/sim/robot", "toolcog/lab/augmentation/part")) for k in asked
    )
    assert not any("robot/part" in k for k in asked)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("not json", "cannot read"),
        (json.dumps({"user": "a"}), "expected"),
        (json.dumps({"user": "a:b", "password": "p"}), "may not hold ':'"),
        (json.dumps({"user": "a", "password": ""}), "non-empty"),
    ],
)
def test_bad_credentials_files_are_one_line_errors(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "c.json"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        read_credentials(path)
