"""Coal collision queries: shape pairs, the planar arm against a cylinder, self-collision,
the broad phase, convex hulls and security margins."""

from __future__ import annotations

import coal
import numpy as np
import pytest

from toolcog.errors import GeometryError
from toolcog.kinematics.collision import (
    CollisionChecker,
    shapes_collide,
    shapes_distance,
    with_convex_hulls,
)
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.robot_model import RobotModel

from .conftest import PANDA_HOME

ADJACENT_PLANAR = {frozenset(("link1", "link2")), frozenset(("link2", "link3"))}


def test_boxes_overlap_or_not() -> None:
    box = coal.Box(1.0, 1.0, 1.0)
    here = SE3.identity()
    assert shapes_collide(box, here, box, SE3.from_translation([0.9, 0.0, 0.0]))
    assert not shapes_collide(box, here, box, SE3.from_translation([1.1, 0.2, 0.0]))
    assert shapes_distance(box, here, box, SE3.from_translation([1.5, 0.0, 0.0])) == pytest.approx(
        0.5, abs=1e-6
    )
    assert shapes_distance(box, here, box, SE3.from_translation([0.9, 0.0, 0.0])) < 0.0


def test_sphere_cylinder_distance() -> None:
    sphere, cylinder = coal.Sphere(0.1), coal.Cylinder(0.05, 0.4)
    d = shapes_distance(sphere, SE3.from_translation([0.5, 0.0, 0.0]), cylinder, SE3.identity())
    assert d == pytest.approx(0.5 - 0.1 - 0.05, abs=1e-6)


@pytest.fixture()
def arm_and_post(planar3: RobotModel) -> CollisionChecker:
    checker = CollisionChecker(planar3)
    # A post of diameter 0.1 m at (0.5, 0.2), axis along z.
    checker.add_obstacle("post", coal.Cylinder(0.05, 0.3), SE3.from_translation([0.5, 0.2, 0.0]))
    return checker


def test_planar3_against_cylinder(arm_and_post: CollisionChecker) -> None:
    towards = np.array([np.arctan2(0.2, 0.5), 0.0, 0.0])  # link 2 runs through the post
    assert arm_and_post.in_collision(towards)
    assert set(arm_and_post.colliding_pairs(towards)) == {("link2", "post")}
    assert arm_and_post.min_distance(towards) < 0.0
    away = np.array([-0.8, 0.5, 0.3])
    assert not arm_and_post.in_collision(away)
    assert arm_and_post.colliding_pairs(away) == []
    assert arm_and_post.min_distance(away) > 0.05


def test_self_collision_and_adjacent_links(planar3: RobotModel, rng: np.random.Generator) -> None:
    checker = CollisionChecker(planar3)
    folded = np.array([0.0, 3.0, 1.9])  # beyond the limits: the gripper lands on link 1
    assert checker.colliding_pairs(folded) == [("link1", "link3")]
    assert not checker.in_collision(np.zeros(3))  # links 1-2 and 2-3 touch but are adjacent
    for q in rng.uniform(-np.pi, np.pi, size=(300, 3)):
        reported = {frozenset(p) for p in checker.colliding_pairs(q)}
        assert not reported & ADJACENT_PLANAR


def test_panda_home_is_free(panda: RobotModel) -> None:
    checker = CollisionChecker(panda)
    assert not checker.in_collision(PANDA_HOME)
    assert checker.min_distance(PANDA_HOME) > 0.0
    checker.add_obstacle("table", coal.Box(1.0, 1.0, 0.1), SE3.from_translation([0.4, 0.0, 0.4]))
    pairs = checker.colliding_pairs(PANDA_HOME)
    assert pairs and all("table" in p for p in pairs)


def test_obstacle_errors_and_moves(arm_and_post: CollisionChecker) -> None:
    with pytest.raises(GeometryError, match="post"):
        arm_and_post.add_obstacle("post", coal.Sphere(0.1), SE3.identity())
    with pytest.raises(GeometryError, match="coal shape"):
        arm_and_post.add_obstacle("rock", "sphere", SE3.identity())  # type: ignore[arg-type]
    q = np.array([-0.8, 0.5, 0.3])
    assert not arm_and_post.in_collision(q)
    arm_and_post.set_obstacle_pose("post", SE3.from_translation([0.0, 0.0, 0.0]))
    assert arm_and_post.colliding_pairs(q) == [("link1", "post")]
    with pytest.raises(GeometryError, match="no obstacle"):
        arm_and_post.set_obstacle_pose("rock", SE3.identity())


def _panda_among_boxes(robot: RobotModel, **margins: float) -> CollisionChecker:
    checker = CollisionChecker(robot, **margins)
    checker.add_obstacle("table", coal.Box(1.0, 1.0, 0.05), SE3.from_translation([0.5, 0.0, 0.1]))
    checker.add_obstacle("post", coal.Cylinder(0.05, 0.6), SE3.from_translation([0.4, 0.3, 0.4]))
    return checker


def test_broad_phase_agrees_with_the_pair_loop(panda: RobotModel, rng: np.random.Generator) -> None:
    checker = _panda_among_boxes(panda)
    hits = 0
    for q in rng.uniform(panda.lower, panda.upper, size=(150, panda.nq)):
        colliding = checker.in_collision(q)
        assert colliding == bool(checker.colliding_pairs(q))
        hits += colliding
    assert 10 < hits < 140  # both kinds of configuration were seen


def test_convex_hulls_contain_the_meshes(panda: RobotModel, rng: np.random.Generator) -> None:
    hulls = with_convex_hulls(panda)
    assert [type(o.geometry).__name__ for o in hulls.collision_model.geometryObjects].count(
        "BVHModelOBBRSS"
    ) == 0
    exact, convex = _panda_among_boxes(panda), _panda_among_boxes(hulls)
    assert exact.n_pairs == convex.n_pairs
    extra = 0
    for q in rng.uniform(panda.lower, panda.upper, size=(150, panda.nq)):
        if exact.in_collision(q):
            assert convex.in_collision(q)
        else:
            extra += convex.in_collision(q)
            assert convex.min_distance(q) <= exact.min_distance(q) + 1e-6  # GJK tolerance
    assert extra < 30  # conservative, but not by much


def test_margins_widen_collisions(panda: RobotModel) -> None:
    """A pair closer than its margin collides: world margins for obstacles, self margins
    for the robot's own pairs."""
    d_self = CollisionChecker(panda).min_distance(PANDA_HOME)
    assert d_self > 0
    assert not CollisionChecker(panda, world_margin=1.0).in_collision(PANDA_HOME)
    assert not CollisionChecker(panda, self_margin=0.5 * d_self).in_collision(PANDA_HOME)
    assert CollisionChecker(panda, self_margin=2.0 * d_self).in_collision(PANDA_HOME)
    box = SE3.from_translation([0.3, 0.0, 0.1])
    probe = CollisionChecker(panda, self_margin=0.0)
    probe.add_obstacle("box", coal.Box(0.1, 0.1, 0.1), box)
    d_box = probe.min_distance(PANDA_HOME)
    assert d_box > 0
    for margin, expected in ((0.5, False), (2.0, True)):
        checker = CollisionChecker(panda, world_margin=margin * d_box)
        checker.add_obstacle("box", coal.Box(0.1, 0.1, 0.1), box)
        assert checker.in_collision(PANDA_HOME) == expected
    with pytest.raises(GeometryError, match="margins"):
        CollisionChecker(panda, self_margin=-0.1)
