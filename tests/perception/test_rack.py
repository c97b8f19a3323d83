"""The rack's tool from two coloured views: fused, normals facing each camera, segmented."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolcog.perception.rack import perceive_rack_tool
from toolcog.perception.segmentation import segment_rack_tool


@dataclass(frozen=True)
class _View:
    points: np.ndarray
    colours: np.ndarray
    viewpoint: np.ndarray


def _view(rng: np.random.Generator, eye: tuple[float, float, float], n: int) -> _View:
    """The board x = 1 and a stick hanging 4 cm in front of it, as seen from ``eye``."""
    yz = rng.uniform([-0.4, 0.0], [0.4, 1.2], (n, 2))
    board = np.column_stack([np.full(n, 1.0), yz]) + rng.normal(0, 0.001, (n, 3))
    stick = np.column_stack(
        [np.full(n // 5, 0.96), rng.uniform(-0.015, 0.015, n // 5), rng.uniform(0.3, 0.7, n // 5)]
    )
    points = np.vstack([board, stick])
    return _View(points, np.full_like(points, 0.5), np.array(eye))


def test_two_views_give_one_tool_with_normals_facing_their_cameras() -> None:
    rng = np.random.default_rng(7)
    views = [_view(rng, (0.0, -0.3, 0.9), 8000), _view(rng, (0.0, 0.3, 0.4), 6000)]
    scene = perceive_rack_tool(views)
    assert scene.view_of.tolist() == [0] * 9600 + [1] * 7200
    on_stick = scene.points[:, 0] < 0.98
    assert set(scene.tool.tolist()) == set(np.flatnonzero(on_stick).tolist())
    np.testing.assert_array_equal(scene.tool_points, scene.points[scene.tool])
    for k, view in enumerate(views):
        mine = scene.view_of == k
        towards = view.viewpoint - scene.points[mine]
        assert np.all(np.einsum("ij,ij->i", scene.normals[mine], towards) >= 0)
    # the same cluster as segmenting the fused points by hand from the cameras' middle
    by_hand = segment_rack_tool(
        scene.points, viewpoint=np.mean([v.viewpoint for v in views], axis=0), cluster_eps=0.03
    )
    np.testing.assert_array_equal(np.sort(by_hand.tool.indices), np.sort(scene.tool))
