"""``toolcog learn``: learns, caches, relearns with --force or other settings, rejects bad
input."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from toolcog.cli import main


def _learn(*args, env_dir):
    env = {**os.environ, "TOOLCOG_CACHE": str(env_dir), "OMP_NUM_THREADS": "1"}
    return subprocess.run(
        [sys.executable, "-m", "toolcog.cli", "learn", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )


def _learn_here(capsys, *args):
    """``toolcog learn ARGS`` in this process: (exit code, stdout, stderr)."""
    capsys.readouterr()
    code = main(["learn", *args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_learn_caches_and_relearns(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("TOOLCOG_CACHE", str(tmp_path))
    out = tmp_path / "templates"
    first = _learn("lift", "--trials", "3", "--out", str(out), "--json", env_dir=tmp_path)
    assert first.returncode == 0, first.stderr
    summary = json.loads(first.stdout)
    assert summary["cached"] is False and summary["trials"]["attempted"] == 3
    assert summary["request"]["trials"] == 3 and summary["request"]["seed"] == 0
    assert (out / "lift.json").is_file() and (out / "lift.png").stat().st_size > 1000
    # The same request is served from the cache.
    code, stdout, _ = _learn_here(capsys, "lift", "--trials", "3", "--out", str(out), "--json")
    assert code == 0 and json.loads(stdout)["cached"] is True
    # Another request (here: 2 trials) is not: it relearns and says why.
    code, stdout, _ = _learn_here(capsys, "lift", "--trials", "2", "--out", str(out))
    assert code == 0
    assert "was made with trials=3, seed=0" in stdout and "relearning with trials=2" in stdout
    assert json.loads((out / "lift.json").read_text())["trials"]["attempted"] == 2
    code, stdout, _ = _learn_here(
        capsys, "lift", "--trials", "2", "--force", "--out", str(out), "--json"
    )
    forced = json.loads(stdout)
    assert code == 0 and forced["cached"] is False and forced["stale_cache"] is None


def test_learn_bad_input(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("TOOLCOG_CACHE", str(tmp_path))
    for args, message in (
        (["juggle"], "unknown task 'juggle'"),
        (["lift", "--seed", "-1"], "--seed must be an integer >= 0, got -1"),
        (["lift", "--trials", "0"], "--trials 0 is below the minimum 1"),
    ):
        code, _, stderr = _learn_here(capsys, *args)
        assert code == 2 and message in stderr and len(stderr.strip().splitlines()) == 1
    (tmp_path / "templates").mkdir()
    (tmp_path / "templates" / "lift.json").write_text("garbage")
    code, _, stderr = _learn_here(capsys, "lift")
    assert code == 2 and "lift.json" in stderr and len(stderr.strip().splitlines()) == 1
