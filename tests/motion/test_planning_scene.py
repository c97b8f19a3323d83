"""Planning-scene primitives: checked on construction, turned into Coal shapes, and the
table and rack placed exactly as the simulated world builds them."""

from __future__ import annotations

import coal
import numpy as np
import pytest

from toolcog.errors import GeometryError
from toolcog.kinematics.collision import shapes_collide
from toolcog.kinematics.poses import SE3
from toolcog.motion.planning_scene import (
    Box,
    ConvexMesh,
    Cylinder,
    PlanningScene,
    pedestal,
    tabletop_obstacles,
    to_coal,
)
from toolcog.sim.world import World, WorldLayout


def test_primitives_are_checked() -> None:
    with pytest.raises(GeometryError, match="size"):
        Box("b", (0.1, 0.0, 0.1), SE3.identity())
    with pytest.raises(GeometryError, match="radius"):
        Cylinder("c", -0.1, 0.2, SE3.identity())
    with pytest.raises(GeometryError, match="vertices"):
        ConvexMesh("m", np.zeros((3, 3)), SE3.identity())
    box = Box("b", (0.1, 0.1, 0.1), SE3.identity())
    with pytest.raises(GeometryError, match="repeat: b"):
        PlanningScene((box, box))


def test_to_coal_shapes_have_the_right_extent() -> None:
    here = SE3.identity()
    probe = coal.Sphere(0.01)
    cube = to_coal(Box("b", (0.2, 0.4, 0.6), here))
    assert shapes_collide(cube, here, probe, SE3.from_translation([0.1, 0.2, 0.3]))
    assert not shapes_collide(cube, here, probe, SE3.from_translation([0.12, 0.0, 0.0]))
    can = to_coal(Cylinder("c", 0.05, 0.4, here))
    assert shapes_collide(can, here, probe, SE3.from_translation([0.0, 0.0, 0.205]))
    assert not shapes_collide(can, here, probe, SE3.from_translation([0.07, 0.0, 0.0]))
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    hull = to_coal(ConvexMesh("m", corners * 0.1, here))
    assert shapes_collide(hull, here, probe, SE3.from_translation([0.05, 0.05, 0.05]))
    assert not shapes_collide(hull, here, probe, SE3.from_translation([0.15, 0.05, 0.05]))


def test_pedestal_reaches_the_floor() -> None:
    box = pedestal(SE3.from_translation([0.2, 0.1, 0.72]), (0.25, 0.3))
    assert box.size == (0.25, 0.3, 0.72)
    np.testing.assert_allclose(box.pose.translation, [0.2, 0.1, 0.36])
    with pytest.raises(GeometryError, match="above the floor"):
        pedestal(SE3.identity(), (0.2, 0.2))


def test_table_and_rack_match_the_simulated_world() -> None:
    layout = WorldLayout()
    scene = tabletop_obstacles(layout)
    world = World(layout, cameras=())
    boxes: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    for entity in world.scene.get_entities():
        for component in entity.get_components():
            shapes = getattr(component, "collision_shapes", None)
            if not shapes or entity.name.startswith("panda") or entity.name.startswith("torso"):
                continue
            for shape in shapes:
                if hasattr(shape, "half_size"):
                    boxes.setdefault(entity.name, []).append(
                        (np.asarray(entity.pose.p), 2 * np.asarray(shape.half_size))
                    )
    seen = 0
    for primitive in scene.obstacles:
        assert isinstance(primitive, Box)
        name = "table_leg" if primitive.name.startswith("table_leg") else primitive.name
        if name == "floor":
            continue
        candidates = boxes[name]
        assert any(
            np.allclose(center, primitive.pose.translation, atol=1e-6)
            and np.allclose(size, primitive.size, atol=1e-6)
            for center, size in candidates
        ), primitive.name
        seen += 1
    assert seen == 8  # table top, 4 legs, shelf, board, base
