"""Issue 10's big inputs, timed: each must be refused in under a second with under 500 MB.

Every case runs ``toolcog`` in its own process. Printed per case: the exit code; the wall
time of the whole process (interpreter start and imports included); the time of the
command itself, measured inside the process around ``toolcog.cli.main`` with the modules the
commands use already imported; the process's peak RSS (its VmHWM); and its stderr.
The dense cloud is not refused: it is thinned, and its time, memory and candidate count are
printed beside those of the same surface seen at 20 k points.

Run: OMP_NUM_THREADS=1 python benchmarks/hardening.py [--work DIR] [--skip-dense]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
TASK = str(ROOT / "config" / "planar" / "task1.yaml")
TOOL = ROOT / "config" / "planar" / "tools" / "tool1.yaml"

#: imported before the timer starts: what the commands import on their first call
WARM = (
    "toolcog.planar.solve toolcog.planar.tool2d toolcog.planar.task toolcog.planar.experiment "
    "toolcog.perception.detect toolcog.perception.from_acquisition toolcog.perception.cloud "
    "toolcog.functionality.config toolcog.functionality.template "
    "toolcog_services.augmentation.client toolcog_services.control "
    "toolcog_services.stack_config tqdm"
)
RUNNER = f"""
import importlib, sys, time
for name in {WARM.split()!r}:
    importlib.import_module(name)
from toolcog.cli import main
start = time.perf_counter()
try:
    code = main(sys.argv[1:])
except SystemExit as stop:
    code = int(stop.code or 0)
sys.stderr.write(f"\\n@command_s {{time.perf_counter() - start:.4f}}\\n")
# VmHWM starts afresh at exec (wait4's rusage would also count the forking parent)
sys.stderr.write("@" + next(l for l in open("/proc/self/status") if l.startswith("VmHWM")))
sys.exit(code)
"""


def run_measured(argv: list[str], env: dict[str, str] | None = None) -> dict[str, object]:
    """One ``toolcog ARGV`` process: exit code, wall and command times [s], the peak RSS
    of that process [MB] (its VmHWM), stderr lines and stdout."""
    start = time.perf_counter()
    process = subprocess.Popen(
        [sys.executable, "-c", RUNNER, *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**os.environ, "OMP_NUM_THREADS": "1", **(env or {})},
    )
    assert process.stdout is not None and process.stderr is not None
    out = process.stdout.read()
    err = process.stderr.read()
    process.wait()
    wall = time.perf_counter() - start
    lines = [line for line in err.decode(errors="replace").splitlines() if line.strip()]
    command_s = next((float(x.split()[1]) for x in lines if x.startswith("@command_s")), None)
    rss_kb = next((int(x.split()[1]) for x in lines if x.startswith("@VmHWM")), 0)
    return {
        "code": process.returncode,
        "wall_s": wall,
        "command_s": command_s,
        "rss_mb": rss_kb / 1024,
        "stderr": [x for x in lines if not x.startswith("@")],
        "stdout": out.decode(errors="replace"),
    }


def write_yaml(path: Path, data: object) -> str:
    path.write_text(yaml.safe_dump(data))
    return str(path)


def square(side: float) -> dict[str, object]:
    return {"outline": [[0, 0], [side, 0], [side, side], [0, side]]}


def dense_clouds(work: Path) -> tuple[Path, Path]:
    """The l_tool seen by three cameras: ~20 k points at 640x480, ~2 M at 6400x4800."""
    from toolcog.kinematics.poses import SE3
    from toolcog.objects.library import make_object
    from toolcog.objects.sampling import cast_view, look_at_camera
    from toolcog.perception.cloud import write_cloud

    small, dense = work / "l_tool_20k.ply", work / "l_tool_2m.ply"
    obj = make_object("l_tool")
    centre = obj.mesh.bounds.mean(axis=0)
    for path, (w, h, per_view) in ((small, (640, 480, 7000)), (dense, (6400, 4800, None))):
        if path.exists():
            continue
        rng = np.random.default_rng(0)
        views = [
            cast_view(
                obj.mesh,
                SE3.identity(),
                look_at_camera(centre, 0.7, az, 0.8, width=w, height=h),
                rng,
                per_view,
            )
            for az in (2.0, 3.5, 5.0)
        ]
        points = np.vstack([v.points for v in views])
        normals = np.vstack([v.normals for v in views])
        if len(points) > 2_000_000:
            keep = np.sort(rng.choice(len(points), 2_000_000, replace=False))
            points, normals = points[keep], normals[keep]
        write_cloud(path, points, normals)
    return small, dense


def lying_plys(work: Path) -> dict[str, Path]:
    """The PLY files of the issue: a 2^31-vertex header, more declared than held, a
    truncated binary body, an ``inf`` token."""
    from toolcog.perception.cloud import write_cloud

    rng = np.random.default_rng(0)
    points = rng.normal(scale=0.05, size=(20_000, 3))
    good = work / "good.ply"
    write_cloud(good, points)
    raw = good.read_bytes()
    body = raw.index(b"end_header\n") + len(b"end_header\n")
    files = {
        "claims 2^31": raw[:body].replace(b"vertex 20000", b"vertex 2147483648") + raw[body:],
        "claims more": raw[:body].replace(b"vertex 20000", b"vertex 40000") + raw[body:],
        "truncated": raw[: body + (len(raw) - body) // 2],
    }
    paths = {}
    for name, content in files.items():
        paths[name] = work / f"{name.replace(' ', '_').replace('^', '')}.ply"
        paths[name].write_bytes(content)
    ascii_path = work / "inf_token.ply"
    write_cloud(ascii_path, points, ascii=True)
    lines = ascii_path.read_text().splitlines()
    lines[-100] = "inf " + " ".join(lines[-100].split()[1:])
    ascii_path.write_text("\n".join(lines) + "\n")
    paths["inf token"] = ascii_path
    return paths


def cases(work: Path) -> list[tuple[str, list[str], dict[str, str]]]:
    tool = yaml.safe_load(TOOL.read_text())
    task = yaml.safe_load(Path(TASK).read_text())
    config = yaml.safe_load((ROOT / "config" / "acquisition.yaml").read_text())
    blocker = work / "a-file"
    blocker.write_text("")
    big = write_yaml(work / "square100.yaml", square(100.0))
    five = write_yaml(work / "square5.yaml", square(5.0))
    fine = write_yaml(work / "spacing.yaml", {**tool, "push_spacing": 1e-7})
    text = write_yaml(work / "text.yaml", {**tool, "push_spacing": "0.004"})
    huge = write_yaml(work / "huge.yaml", {**task, "target": [1e308, 0.0]})
    truthy = write_yaml(
        work / "truthy.yaml", {**task, "object": {**task["object"], "radius": True}}
    )
    voxel = write_yaml(work / "voxel.yaml", {**config, "voxel_size": 1e-9})
    (work / "latin1.yaml").write_bytes("outline: [[0, 0]] # caf\xe9\n".encode("latin-1"))
    plys = lying_plys(work)
    planar = ["planar", "--task", TASK, "--tool"]
    detect = ["detect", "--template", "example:push-forward", "--cloud"]
    plan = ["plan", "--connect", "tcp/127.0.0.1:9", "--task", TASK, "--tool"]
    out: list[tuple[str, list[str], dict[str, str]]] = [
        ("planar: 100 m square outline", [*planar, big], {}),
        ("planar: 5 m square outline", [*planar, five], {}),
        ("plan (service rule): 5 m square", [*plan, five], {}),
        ("planar: push_spacing 1e-7", [*planar, fine], {}),
        ("plan: push_spacing '0.004' (text)", [*plan, text], {}),
        ("planar: --nsim 1e9", [*planar, str(TOOL), "--nsim", "1000000000"], {}),
        ("planar: target 1e308", ["planar", "--task", huge, "--tool", str(TOOL)], {}),
        ("planar: radius: true", ["planar", "--task", truthy, "--tool", str(TOOL)], {}),
        ("planar: latin-1 tool YAML", [*planar, str(work / "latin1.yaml")], {}),
        ("planar-experiment: --seeds 1e9", ["planar-experiment", "--seeds", "1000000000"], {}),
        ("planar-experiment: --extra-levels -5", ["planar-experiment", "--extra-levels", "-5"], {}),
        ("planar-experiment: --out a file", ["planar-experiment", "--out", str(blocker)], {}),
        ("learn: voxel_size 1e-9", ["learn", "lift", "--config", voxel], {}),
        ("learn: TOOLCOG_CACHE=/proc/x", ["learn", "lift"], {"TOOLCOG_CACHE": "/proc/x"}),
        ("detect: --seed -1", [*detect, "l_tool", "--seed", "-1"], {}),
        ("plan: --timeout -5", [*plan, str(TOOL), "--timeout", "-5"], {}),
        ("up: --timeout -1", ["up", "--run-dir", str(work / "run"), "--timeout", "-1"], {}),
    ]
    out += [(f"detect: PLY {name}", [*detect, str(path)], {}) for name, path in plys.items()]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, default=Path("/tmp/toolcog-hardening"))
    parser.add_argument("--skip-dense", action="store_true", help="skip the 2 M-point cloud")
    args = parser.parse_args()
    args.work.mkdir(parents=True, exist_ok=True)
    print(f"{'case':<40} {'exit':>4} {'process s':>9} {'command s':>9} {'RSS MB':>7}  stderr")
    worst = {"command_s": 0.0, "rss_mb": 0.0}
    for name, argv, env in cases(args.work):
        r = run_measured(argv, env)
        line = r["stderr"][-1] if r["stderr"] else ""  # type: ignore[index]
        print(
            f"{name:<40} {r['code']:>4} {r['wall_s']:>9.2f} {r['command_s']:>9.3f} "
            f"{r['rss_mb']:>7.0f}  {len(r['stderr'])} line: {line[:90]}"  # type: ignore[arg-type]
        )
        worst = {k: max(worst[k], float(r[k])) for k in worst}  # type: ignore[arg-type]
    print(
        f"slowest refusal {worst['command_s']:.3f} s in the command; most RSS {worst['rss_mb']:.0f} MB"
    )
    if args.skip_dense:
        return
    small, dense = dense_clouds(args.work)
    for path in (small, dense):
        r = run_measured(
            ["detect", "--cloud", str(path), "--template", "example:push-forward", "--json"]
        )
        found = json.loads(r["stdout"])["candidates"] if r["code"] == 0 else []  # type: ignore[arg-type]
        print(
            f"detect {path.name:<28} exit {r['code']}, {r['wall_s']:.1f} s process, "
            f"{r['command_s']:.1f} s command, {r['rss_mb']:.0f} MB, {len(found)} candidates"
        )


if __name__ == "__main__":
    main()
