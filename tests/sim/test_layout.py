"""The world's layout is plain data: importable, and usable, without SAPIEN."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

from toolcog.sim.layout import WorldLayout


def test_layout_and_the_sim_package_import_without_sapien() -> None:
    code = (
        "import sys, toolcog.sim, toolcog.sim.layout, toolcog.kinematics.pinhole; "
        "print('sapien' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_table_top_box_sits_under_the_table_height() -> None:
    layout = WorldLayout(table_center=(1.0, 0.5), table_size=(0.8, 1.6), table_z=0.7)
    half, centre = layout.table_top()
    np.testing.assert_allclose(half, [0.4, 0.8, 0.025])
    np.testing.assert_allclose(centre, [1.0, 0.5, 0.7 - 0.025])
