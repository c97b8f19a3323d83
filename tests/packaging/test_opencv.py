"""One OpenCV per environment: SAPIEN's in .venv, the PPF peer's in .venv-opencv.

opencv-python (a requirement of SAPIEN) and opencv-contrib-python-headless (the `opencv-ppf`
extra: `cv2.ppf_match_3d`, the peer of benchmarks/perception_ppf.py) install the same `cv2`
package; in one environment the last one installed wins, and uninstalling either breaks the
other. scripts/setup.sh keeps them apart: .venv holds toolcog[full] with opencv-python only,
.venv-opencv holds toolcog[perception,opencv-ppf] with the contrib build and no SAPIEN.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import json
import re
import subprocess
import sys
from pathlib import Path

import cv2
import pytest
import sapien

ROOT = Path(__file__).resolve().parents[2]
PEER_PYTHON = ROOT / ".venv-opencv" / "bin" / "python"


def opencv_distributions() -> list[str]:
    names = {d.metadata["Name"].lower() for d in importlib.metadata.distributions()}
    return sorted(n for n in names if n.startswith("opencv"))


def test_this_environment_holds_sapiens_opencv_only() -> None:
    assert opencv_distributions() == ["opencv-python"]
    record = importlib.metadata.distribution("opencv-python").files or []
    assert Path(cv2.__file__).resolve() in {Path(str(f.locate())).resolve() for f in record}


# SAPIEN's legacy CPU active-light depth sensor: it calls cv2.rgbd (OpenCV 4's contrib) and
# np.float (gone since numpy 1.24), so it cannot run with numpy 2 whatever OpenCV is installed.
# toolcog's cameras render colour and positions directly and never use it.
SAPIEN_DEAD_PATH = "sensor/depth_processor.py"


def test_cv2_has_everything_sapien_calls() -> None:
    # Every `cv2.NAME` in SAPIEN's own Python code (the stereo depth sensor), looked up here.
    package = Path(sapien.__file__).parent
    used = set()
    for source in package.rglob("*.py"):
        if source.relative_to(package).as_posix() != SAPIEN_DEAD_PATH:
            used |= set(re.findall(r"\bcv2\.(\w+)", source.read_text(errors="replace")))
    assert {"stereoRectify", "initUndistortRectifyMap", "CV_32F"} <= used
    assert sorted(name for name in used if not hasattr(cv2, name)) == []
    sensor = importlib.import_module("sapien.sensor")  # the modules that call cv2
    assert sensor.StereoDepthSensor is not None


def test_toolcog_never_uses_sapiens_cpu_depth_sensor() -> None:
    sources = [*ROOT.glob("toolcog/**/*.py"), *ROOT.glob("benchmarks/*.py")]
    assert len(sources) > 50
    users = [p for p in sources if re.search(r"sapien\.sensor|ActiveLightSensor", p.read_text())]
    assert users == []


PEER_CHECK = """
import importlib.metadata, json
import numpy as np
import cv2
names = sorted({d.metadata["Name"].lower() for d in importlib.metadata.distributions()})
try:
    import sapien
except ImportError:
    has_sapien = False
else:
    has_sapien = True
# Train on a small cloud (points + normals) and find it again, shifted.
rng = np.random.default_rng(0)
points = rng.uniform(-0.05, 0.05, (400, 3))
points[:, 2] = 0.02 * np.sin(40 * points[:, 0]) * np.cos(30 * points[:, 1])
normals = np.column_stack([-0.8 * np.cos(40 * points[:, 0]) * np.cos(30 * points[:, 1]),
                           0.6 * np.sin(40 * points[:, 0]) * np.sin(30 * points[:, 1]),
                           np.ones(len(points))])
normals /= np.linalg.norm(normals, axis=1, keepdims=True)
model = np.hstack([points, normals]).astype(np.float32)
detector = cv2.ppf_match_3d_PPF3DDetector(0.05, 0.05)
detector.trainModel(model)
scene = model.copy()
scene[:, :3] += (0.1, -0.2, 0.3)
poses = detector.match(scene, 1.0, 0.05)
best = poses[0].pose
print(json.dumps({"opencv": [n for n in names if n.startswith("opencv")], "sapien": has_sapien,
                  "translation": [float(v) for v in best[:3, 3]]}))
"""


def peer(*args: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    assert PEER_PYTHON.exists(), "no .venv-opencv: run scripts/setup.sh"
    return subprocess.run(
        [str(PEER_PYTHON), *args], capture_output=True, text=True, timeout=timeout, cwd=ROOT
    )


def test_the_peer_environment_has_opencvs_ppf_and_no_sapien() -> None:
    done = peer("-c", PEER_CHECK)
    assert done.returncode == 0, done.stderr[-3000:]
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["opencv"] == ["opencv-contrib-python-headless"]
    assert report["sapien"] is False
    assert report["translation"] == pytest.approx([0.1, -0.2, 0.3], abs=0.01)


def test_the_ppf_benchmark_runs_its_opencv_peer_there() -> None:
    done = peer(
        "benchmarks/perception_ppf.py",
        "--variants",
        "0",
        "--opencv-variants",
        "0",
        "--objects",
        "ball",
    )
    assert done.returncode == 0, done.stderr[-3000:]
    rows = [line.split() for line in done.stdout.splitlines()]
    opencv_rows = [row for row in rows if row[1:2] == ["opencv"] and "recall" in row]
    assert {row[0] for row in opencv_rows} == {"push", "pull", "lift"}, done.stdout[-2000:]
    assert sys.executable != str(PEER_PYTHON)
