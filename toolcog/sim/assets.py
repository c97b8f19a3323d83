"""Robot description files made loadable by SAPIEN.

SAPIEN's URDF loader does not resolve ``package://`` mesh paths against a package folder,
so :func:`sapien_urdf` writes a copy of the URDF with those paths made absolute into the
cache folder (``$TOOLCOG_CACHE/sapien_urdf``, default ``~/.cache/toolcog``). Only the URDF
text is copied; the meshes stay where their package installed them.
"""

from __future__ import annotations

import hashlib
import os
import stat
import tempfile
from pathlib import Path

from toolcog.functionality.template import cache_root
from toolcog.kinematics.robot_model import example_robot_data_share


def sapien_urdf(urdf: Path) -> Path:
    """A copy of ``urdf`` whose ``package://`` paths are absolute, cached by content."""
    text = urdf.read_text()
    if "package://" in text:
        text = text.replace("package://", str(example_robot_data_share()) + "/")
    digest = hashlib.sha1(text.encode()).hexdigest()[:12]
    out = cache_root() / "sapien_urdf" / f"{urdf.stem}-{digest}.urdf"
    if not out.is_file():
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(text)
        tmp.replace(out)
    return out


def ensure_runtime_dir() -> None:
    """Point ``XDG_RUNTIME_DIR`` at an existing 0700 folder (Vulkan wants one)."""
    current = os.environ.get("XDG_RUNTIME_DIR")
    if current and Path(current).is_dir():
        mode = stat.S_IMODE(Path(current).stat().st_mode)
        if mode == 0o700:
            return
    folder = Path(tempfile.gettempdir()) / f"toolcog-xdg-{os.getuid()}"
    folder.mkdir(mode=0o700, exist_ok=True)
    folder.chmod(0o700)
    os.environ["XDG_RUNTIME_DIR"] = str(folder)
