"""Fuzz every command with bad input: each case must be one line on stderr and exit 2.

The classes of issue 10: sizes, spacings, counts, encodings, number types, non-finite and
huge values, lying and truncated files, unwritable outputs. Bad values are drawn from seeded
generators over those classes and planted in the project's own valid files, so every case
is a near miss of a real input.

Bounds (guards against runaway work, not timings): in process, each case within
CASE_SECONDS of wall time and CASE_MEMORY bytes of traced allocation (tracemalloc, which
numpy reports to); the subprocess cases within SUBPROCESS_SECONDS (interpreter start
included) and SUBPROCESS_RSS of peak RSS.
"""

from __future__ import annotations

import copy
import os
import socket
import subprocess
import sys
import time
import tracemalloc
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from toolcog.cli import main
from toolcog.perception.cloud import write_cloud

ROOT = Path(__file__).resolve().parents[1]
PLANAR = ROOT / "config" / "planar"
TASK = PLANAR / "task1.yaml"
TOOL = PLANAR / "tools" / "tool1.yaml"
PARAMS = PLANAR / "params.yaml"
ACQUISITION = ROOT / "config" / "acquisition.yaml"

CASE_SECONDS = 10.0
CASE_MEMORY = 150 * 2**20
SUBPROCESS_SECONDS = 120.0
SUBPROCESS_RSS = 500 * 2**20

#: values no numeric field accepts: booleans, numbers as text, non-finite, huge
BAD_NUMBERS: list[Any] = [
    True,
    False,
    "0.004",
    "1e308",
    float("inf"),
    float("-inf"),
    float("nan"),
    1e308,
    -1e308,
    10**30,
]
#: encodings that are not UTF-8 text
BAD_BYTES = [
    "radius: 0.04 # caf\xe9\n".encode("latin-1"),
    "outline: [[0, 0]]\n".encode("utf-16"),
    bytes(range(256)),
]


def run_here(capsys: pytest.CaptureFixture[str], argv: list[str]) -> tuple[int, str]:
    """``toolcog ARGV`` in this process, bounded: (exit code, stderr)."""
    capsys.readouterr()
    tracemalloc.start()
    start = time.monotonic()
    try:
        code = main(argv)
    except SystemExit as stop:  # argparse's usage errors
        code = int(stop.code or 0)
    finally:
        elapsed = time.monotonic() - start
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    err = capsys.readouterr().err
    assert elapsed < CASE_SECONDS, f"{argv}: {elapsed:.1f} s"
    assert peak < CASE_MEMORY, f"{argv}: {peak / 2**20:.0f} MB traced"
    return code, err


def assert_refused(capsys: pytest.CaptureFixture[str], argv: list[str], *words: str) -> str:
    code, err = run_here(capsys, argv)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1, f"{argv}: exit {code}, stderr:\n{err}"
    assert lines[0].startswith(f"toolcog {argv[0]}: error: "), lines[0]
    for word in words:
        assert word in lines[0], f"{argv}: {word!r} not in {lines[0]!r}"
    return lines[0]


def numeric_leaves(data: Any, path: tuple[Any, ...] = ()) -> Iterator[tuple[Any, ...]]:
    """Paths of every number (not bool) in parsed YAML."""
    if isinstance(data, dict):
        for key, value in data.items():
            yield from numeric_leaves(value, (*path, key))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            yield from numeric_leaves(value, (*path, i))
    elif isinstance(data, int | float) and not isinstance(data, bool):
        yield path


def planted(source: Path, rng: np.random.Generator, n: int) -> Iterator[dict[str, Any]]:
    """``n`` copies of a YAML file, each with one number replaced by a bad one."""
    data = yaml.safe_load(source.read_text())
    leaves = list(numeric_leaves(data))
    for _ in range(n):
        copy_ = copy.deepcopy(data)
        path = leaves[rng.integers(len(leaves))]
        node = copy_
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = BAD_NUMBERS[rng.integers(len(BAD_NUMBERS))]
        yield copy_


def write_yaml(path: Path, data: Any) -> Path:
    path.write_text(yaml.safe_dump(data))
    return path


def square(side: float) -> dict[str, Any]:
    return {"outline": [[0, 0], [side, 0], [side, side], [0, side]]}


# --- planar ---------------------------------------------------------------------------------


def test_planar_refuses_bad_tools_tasks_and_budgets(tmp_path: Path, capsys) -> None:
    rng = np.random.default_rng(10)
    planar = ["planar", "--task", str(TASK), "--tool"]
    # sizes: outlines past the limits, drawn log-uniform up to a kilometre
    for k, side in enumerate(10 ** rng.uniform(np.log10(2.5), 3, 4)):
        tool = write_yaml(tmp_path / f"big{k}.yaml", square(float(side)))
        assert_refused(capsys, [*planar, str(tool)], "outline is", "above the maximum")
    thin = {"outline": [[0, 0], [1.8, 0], [1.8, 0.5], [0, 0.5]]}
    assert_refused(capsys, [*planar, str(write_yaml(tmp_path / "box.yaml", thin))], "m^2")
    angles = np.linspace(0, 2 * np.pi, 500, endpoint=False)
    ring = {"outline": (0.1 * np.c_[np.cos(angles), np.sin(angles)]).tolist()}
    assert_refused(capsys, [*planar, str(write_yaml(tmp_path / "ring.yaml", ring))], "vertices")
    # spacings: down to 1e-12 m, and below zero
    for k, spacing in enumerate([*(10 ** rng.uniform(-12, np.log10(0.0049), 4)), 0.0, -0.01]):
        field = ("push_spacing", "grasp_spacing")[k % 2]
        data = {**yaml.safe_load(TOOL.read_text()), field: float(spacing)}
        tool = write_yaml(tmp_path / f"spacing{k}.yaml", data)
        assert_refused(capsys, [*planar, str(tool)], field)
    # number types, non-finite and huge values, planted in the real tool, task and params
    for k, data in enumerate(planted(TOOL, rng, 8)):
        assert_refused(capsys, [*planar, str(write_yaml(tmp_path / f"t{k}.yaml", data))])
    for k, data in enumerate(planted(TASK, rng, 8)):
        task = write_yaml(tmp_path / f"task{k}.yaml", data)
        assert_refused(capsys, ["planar", "--task", str(task), "--tool", str(TOOL)])
    for k, data in enumerate(planted(PARAMS, rng, 6)):
        params = write_yaml(tmp_path / f"p{k}.yaml", data)
        assert_refused(capsys, [*planar, str(TOOL), "--params", str(params)])
    far = {**yaml.safe_load(TASK.read_text()), "target": [1e6, 0.0]}
    task = write_yaml(tmp_path / "far.yaml", far)
    assert_refused(capsys, ["planar", "--task", str(task), "--tool", str(TOOL)], "target")
    fine = write_yaml(tmp_path / "fine.yaml", {"sweep_step": 1e-9})
    assert_refused(capsys, [*planar, str(TOOL), "--params", str(fine)], "sweep_step")
    # encodings
    for k, raw in enumerate(BAD_BYTES):
        (tmp_path / f"enc{k}.yaml").write_bytes(raw)
        assert_refused(capsys, [*planar, str(tmp_path / f"enc{k}.yaml")], "not UTF-8")
    # counts
    for option, value in (("--nsim", "0"), ("--nsim", "1000000000"), ("--seed", "-1")):
        assert_refused(capsys, [*planar, str(TOOL), option, value], option)
    assert_refused(capsys, [*planar, str(TOOL), "--nsim", "many"], "--nsim")


def test_the_service_shares_the_cli_limits() -> None:
    """The augmentation service parses request tools with the same rule (and message)."""
    from toolcog.errors import ConfigError
    from toolcog.messages.augmentation import ToolSpec
    from toolcog_services.augmentation.solver import parse_request_tool

    for data in (square(5.0), {**square(0.2), "push_spacing": 1e-7}):
        with pytest.raises(ConfigError, match=r"above the maximum|below the minimum"):
            parse_request_tool(ToolSpec(name="bad", data=data))
    with pytest.raises(ConfigError, match="valid number"):
        parse_request_tool(ToolSpec(name="text", data={**square(0.2), "push_spacing": "0.004"}))


# --- planar-experiment ----------------------------------------------------------------------


def test_planar_experiment_refuses_bad_budgets_and_outputs(tmp_path: Path, capsys) -> None:
    out = ["--out", str(tmp_path / "report")]
    for args, word in (
        (["--seeds", "1000000000"], "--seeds"),
        (["--seeds", "0"], "--seeds"),
        (["--nsim", "-3"], "--nsim"),
        (["--levels", "0"], "--levels"),
        (["--levels", *["400"] * 17], "--levels"),
        (["--extra-levels", "-5"], "--extra-levels"),
        (["--extra-levels", "400000"], "--extra-levels"),
    ):
        assert_refused(capsys, ["planar-experiment", *out, *args], word)
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    for folder in (blocker, blocker / "below", Path("/proc/toolcog-no")):
        assert_refused(capsys, ["planar-experiment", "--out", str(folder)], "--out")
    tool = write_yaml(tmp_path / "big.yaml", square(100.0))
    assert_refused(capsys, ["planar-experiment", *out, "--tools", str(tool)], "outline")
    assert not (tmp_path / "report" / "summary.md").exists()


# --- detect ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def small_cloud() -> tuple[np.ndarray, np.ndarray]:
    """A 0.2 m x 0.04 m x 0.02 m box's surface, 1500 points with outward normals."""
    rng = np.random.default_rng(3)
    size = np.array([0.2, 0.04, 0.02])
    points = rng.uniform(-0.5, 0.5, (1500, 3))
    axis = rng.integers(3, size=1500)
    points[np.arange(1500), axis] = np.sign(points[np.arange(1500), axis]) * 0.5
    normals = np.zeros_like(points)
    normals[np.arange(1500), axis] = np.sign(points[np.arange(1500), axis])
    return points * size, normals


def lying_plys(tmp_path: Path, points: np.ndarray, rng: np.random.Generator) -> Iterator[Path]:
    """PLY files that lie about, or break, their contents."""
    good = tmp_path / "good.ply"
    write_cloud(good, points)
    raw = good.read_bytes()
    head_end = raw.index(b"end_header\n") + len(b"end_header\n")
    head, body = raw[:head_end], raw[head_end:]
    count = f"element vertex {len(points)}".encode()
    for k, claim in enumerate([len(points) + 1, int(rng.integers(2, 10)) * len(points), 2**31]):
        path = tmp_path / f"claims{k}.ply"
        path.write_bytes(head.replace(count, f"element vertex {claim}".encode()) + body)
        yield path
    for k, cut in enumerate(rng.integers(1, len(body), 3)):
        path = tmp_path / f"truncated{k}.ply"
        path.write_bytes(head + body[:cut])
        yield path
    path = tmp_path / "trailing.ply"
    path.write_bytes(raw + b"\0" * 24)
    yield path
    text = tmp_path / "ascii.ply"
    write_cloud(text, points, ascii=True)
    lines = text.read_text().splitlines()
    first = next(i for i, line in enumerate(lines) if line == "end_header") + 1
    for k, token in enumerate(["inf", "nan", "abc", "1e400", "0x1p3"]):
        row = int(rng.integers(first, len(lines)))
        broken = list(lines)
        broken[row] = " ".join([token, *broken[row].split()[1:]])
        path = tmp_path / f"token{k}.ply"
        path.write_text("\n".join(broken) + "\n")
        yield path
    path = tmp_path / "fewer_rows.ply"
    path.write_text("\n".join(lines[: len(lines) - 7]) + "\n")
    yield path
    path = tmp_path / "latin1.ply"
    path.write_bytes(("\n".join(lines[:first]) + "\n0.1 0.2 caf\xe9\n").encode("latin-1"))
    yield path


def test_detect_refuses_bad_clouds_and_arguments(tmp_path: Path, capsys, small_cloud) -> None:
    rng = np.random.default_rng(11)
    points, _ = small_cloud
    detect = ["detect", "--template", "example:push-forward", "--cloud"]
    for path in lying_plys(tmp_path, points, rng):
        assert_refused(capsys, [*detect, str(path)], path.name)
    shapes = {
        "flat": points * [1, 1, 0],
        "line": points * [1, 0, 0],
        "point": points * 0,
        "far": points + 1e30,
        "huge": points * 1e30,
        "wide": points * 100,
    }
    for name, cloud in shapes.items():
        write_cloud(tmp_path / f"{name}.ply", cloud)
        assert_refused(capsys, [*detect, str(tmp_path / f"{name}.ply")], f"{name}.ply")
    good = tmp_path / "good.ply"
    write_cloud(good, points)
    (tmp_path / "a-file").write_text("")
    for args, word in (
        (["--seed", "-1"], "--seed"),
        (["--picture", str(tmp_path)], "--picture"),
        (["--picture", str(tmp_path / "a-file" / "p.png")], "--picture"),
        (["--picture", "/proc/toolcog-no/p.png"], "--picture"),
        (["--depth-noise", "nan"], "depth-noise"),
    ):
        cloud = "l_tool" if word == "depth-noise" else str(good)
        assert_refused(capsys, [*detect, cloud, *args], word)


# --- learn ----------------------------------------------------------------------------------


def test_learn_refuses_bad_configs_and_outputs(tmp_path: Path, capsys, monkeypatch) -> None:
    rng = np.random.default_rng(12)
    monkeypatch.setenv("TOOLCOG_CACHE", str(tmp_path / "cache"))
    learn = ["learn", "lift", "--config"]
    config = yaml.safe_load(ACQUISITION.read_text())
    for k, voxel in enumerate([1e-9, 1e-4, 1.0, 0.0]):
        path = write_yaml(tmp_path / f"voxel{k}.yaml", {**config, "voxel_size": voxel})
        assert_refused(capsys, [*learn, str(path)], "voxel_size")
    for k, data in enumerate(planted(ACQUISITION, rng, 10)):
        assert_refused(capsys, [*learn, str(write_yaml(tmp_path / f"a{k}.yaml", data))])
    for k, raw in enumerate(BAD_BYTES):
        (tmp_path / f"enc{k}.yaml").write_bytes(raw)
        assert_refused(capsys, [*learn, str(tmp_path / f"enc{k}.yaml")], "not UTF-8")
    for args, word in ((["--trials", "1000000000"], "--trials"), (["--seed", "-1"], "--seed")):
        assert_refused(capsys, ["learn", "lift", *args], word)
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    assert_refused(capsys, ["learn", "lift", "--out", str(blocker)], "--out")
    monkeypatch.setenv("TOOLCOG_CACHE", "/proc/toolcog-no")
    assert_refused(capsys, ["learn", "lift"], "template cache")


# --- the stack commands ---------------------------------------------------------------------


def test_stack_commands_refuse_bad_arguments(tmp_path: Path, capsys) -> None:
    run_dir = ["--run-dir", str(tmp_path / "run")]
    for timeout in ("-1", "0", "nan", "inf"):
        assert_refused(capsys, ["up", *run_dir, "--timeout", timeout], "--timeout")
        assert_refused(capsys, ["down", *run_dir, "--timeout", timeout], "--timeout")
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    for folder in (blocker, blocker / "below", Path("/proc/toolcog-no")):
        assert_refused(capsys, ["up", "--run-dir", str(folder)], "run folder")
    with socket.socket() as taken:  # a port in use, and an address no machine has (TEST-NET-1)
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        for endpoint in (f"tcp/127.0.0.1:{port}", "tcp/192.0.2.1:17447", "tcp/127.0.0.1:0x1"):
            argv = ["up", *run_dir, "--listen", endpoint, "--timeout", "20"]
            assert_refused(capsys, argv, endpoint)
    plan = ["plan", "--connect", "tcp/127.0.0.1:9", "--task", str(TASK), "--tool"]
    for args, word in (
        (["--timeout", "-5"], "--timeout"),
        (["--nsim", "0"], "--nsim"),
        (["--nsim", "1000000000"], "--nsim"),
        (["--seed", "-1"], "--seed"),
    ):
        assert_refused(capsys, [*plan, str(TOOL), *args], word)
    big = write_yaml(tmp_path / "big.yaml", square(100.0))
    assert_refused(capsys, [*plan, str(big)], "outline")
    text = write_yaml(tmp_path / "text.yaml", {**square(0.2), "push_spacing": "0.004"})
    assert_refused(capsys, [*plan, str(text)], "push_spacing")
    (tmp_path / "latin1.yaml").write_bytes(BAD_BYTES[0])
    assert_refused(capsys, [*plan, str(tmp_path / "latin1.yaml")], "not UTF-8")
    assert not (tmp_path / "run" / "supervisor.pid").exists()


# --- a few as real processes: the exit code and the single stderr line ----------------------


#: runs toolcog in a child and reports its own peak RSS (VmHWM, which starts afresh at exec;
#: the rusage of wait4 would count the pytest process the child was forked from)
RUNNER = """
import sys
from toolcog.cli import main
try:
    code = main(sys.argv[1:])
except SystemExit as stop:
    code = int(stop.code or 0)
hwm = next(l for l in open("/proc/self/status") if l.startswith("VmHWM"))
sys.stderr.write("@" + hwm)
sys.exit(code)
"""


def run_process(argv: list[str], env: dict[str, str] | None = None) -> tuple[int, str, int]:
    """``toolcog ARGV`` as a process: (exit code, stderr without the RSS line, its own peak
    RSS [bytes])."""
    done = subprocess.run(
        [sys.executable, "-c", RUNNER, *argv],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env={**os.environ, **(env or {})},
        timeout=SUBPROCESS_SECONDS,
    )
    lines = done.stderr.decode().splitlines()
    rss = next(int(line.split()[1]) * 1024 for line in lines if line.startswith("@VmHWM"))
    err = "\n".join(line for line in lines if not line.startswith("@VmHWM"))
    return done.returncode, err, rss


def test_refusals_as_processes(tmp_path: Path, small_cloud) -> None:
    big = write_yaml(tmp_path / "big.yaml", square(100.0))
    write_cloud(tmp_path / "cloud.ply", small_cloud[0])
    raw = (tmp_path / "cloud.ply").read_bytes()
    (tmp_path / "cut.ply").write_bytes(raw[: len(raw) - 100])
    voxel = yaml.safe_load(ACQUISITION.read_text())
    config = write_yaml(tmp_path / "voxel.yaml", {**voxel, "voxel_size": 1e-9})
    cases = [
        ["planar", "--task", str(TASK), "--tool", str(big)],
        ["detect", "--cloud", str(tmp_path / "cut.ply"), "--template", "example:push-forward"],
        ["learn", "lift", "--config", str(config)],
        ["up", "--run-dir", str(tmp_path / "run"), "--timeout", "-1"],
    ]
    for argv in cases:
        code, err, rss = run_process(argv, {"TOOLCOG_CACHE": str(tmp_path / "cache")})
        lines = err.strip().splitlines()
        assert code == 2 and len(lines) == 1, f"{argv}: exit {code}\n{err}"
        assert lines[0].startswith(f"toolcog {argv[0]}: error: ")
        assert rss < SUBPROCESS_RSS, f"{argv}: {rss / 2**20:.0f} MB"
    assert not (tmp_path / "run" / "supervisor.pid").exists()  # up started nothing
