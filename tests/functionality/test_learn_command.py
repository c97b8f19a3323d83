"""``toolcog learn``: learns, caches, relearns with --force, rejects bad input."""

from __future__ import annotations

import json
import subprocess
import sys


def _learn(*args, env_dir):
    import os

    env = {**os.environ, "TOOLCOG_CACHE": str(env_dir), "OMP_NUM_THREADS": "1"}
    return subprocess.run(
        [sys.executable, "-m", "toolcog.cli", "learn", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )


def test_learn_caches_and_forces(tmp_path):
    out = tmp_path / "templates"
    first = _learn("lift", "--trials", "3", "--out", str(out), "--json", env_dir=tmp_path)
    assert first.returncode == 0, first.stderr
    summary = json.loads(first.stdout)
    assert summary["cached"] is False and summary["trials"]["attempted"] == 3
    assert (out / "lift.json").is_file() and (out / "lift.png").stat().st_size > 1000
    second = _learn("lift", "--out", str(out), "--json", env_dir=tmp_path)
    assert second.returncode == 0 and json.loads(second.stdout)["cached"] is True
    forced = _learn(
        "lift", "--trials", "2", "--force", "--out", str(out), "--json", env_dir=tmp_path
    )
    assert forced.returncode == 0 and json.loads(forced.stdout)["trials"]["attempted"] == 2


def test_learn_bad_input(tmp_path):
    bad = _learn("juggle", env_dir=tmp_path)
    assert bad.returncode == 2
    assert "unknown task 'juggle'" in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
    (tmp_path / "templates").mkdir()
    (tmp_path / "templates" / "lift.json").write_text("garbage")
    corrupt = _learn("lift", env_dir=tmp_path)
    assert corrupt.returncode == 2 and "lift.json" in corrupt.stderr
