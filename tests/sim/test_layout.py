"""The world's layout is plain data: importable, and usable, without SAPIEN."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

from toolcog.layout import WorldLayout


def test_layout_and_the_sim_package_import_without_sapien() -> None:
    code = (
        "import sys, toolcog.sim, toolcog.layout, toolcog.kinematics.pinhole; "
        "print('sapien' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_table_top_box_sits_under_the_table_height() -> None:
    layout = WorldLayout(table_center=(1.0, 0.5), table_size=(0.8, 1.6), table_z=0.7)
    half, centre = layout.table_top()
    np.testing.assert_allclose(half, [0.4, 0.8, 0.025])
    np.testing.assert_allclose(centre, [1.0, 0.5, 0.7 - 0.025])


def test_static_boxes_stand_where_the_layout_says() -> None:
    layout = WorldLayout()
    boxes = {b.name: b for b in layout.static_boxes()}
    assert [b.name for b in layout.static_boxes()].count("table_leg") == 4
    top = boxes["table"]
    assert np.isclose(top.centre[2] + top.half[2], layout.table_z)
    for leg in (b for b in layout.static_boxes() if b.name == "table_leg"):
        assert np.isclose(leg.centre[2] - leg.half[2], 0.0)  # on the floor
        assert np.isclose(leg.centre[2] + leg.half[2], top.centre[2] - top.half[2])
        assert np.all(np.abs(leg.centre[:2] - top.centre[:2]) < top.half[:2])
    shelf, board, base = (boxes[n] for n in ("rack_shelf", "rack_board", "rack_base"))
    assert np.isclose(shelf.centre[2] + shelf.half[2], layout.rack_z)
    assert np.isclose(base.centre[2] - base.half[2], 0.0)
    assert np.isclose(base.centre[2] + base.half[2], shelf.centre[2] - shelf.half[2])
    # the board's front face is the shelf's -y edge, and it stands on the shelf's top
    assert np.isclose(board.centre[1] + board.half[1], shelf.centre[1] - shelf.half[1])
    assert np.isclose(board.centre[2] - board.half[2], layout.rack_z)
