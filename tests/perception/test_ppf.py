"""Point-pair features (eq. 8), their hash keys and the local transformation (eq. 9)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from toolcog.perception.ppf import (
    Quantisation,
    build_pair_table,
    local_alpha,
    point_pair_features,
    quantise,
    rotations_to_x,
)
from toolcog.perception.surfels import Surfels


def _random_pairs(rng: np.random.Generator, n: int = 500):
    p_i, p_j = rng.uniform(-0.1, 0.1, (n, 3)), rng.uniform(-0.1, 0.1, (n, 3))
    n_i, n_j = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    n_i /= np.linalg.norm(n_i, axis=1, keepdims=True)
    n_j /= np.linalg.norm(n_j, axis=1, keepdims=True)
    return p_i, n_i, p_j, n_j


def test_features_are_invariant_under_a_rigid_transform() -> None:
    rng = np.random.default_rng(0)
    p_i, n_i, p_j, n_j = _random_pairs(rng)
    rot = Rotation.random(random_state=7).as_matrix()
    t = rng.uniform(-1, 1, 3)
    f = point_pair_features(p_i, n_i, p_j, n_j)
    g = point_pair_features(p_i @ rot.T + t, n_i @ rot.T, p_j @ rot.T + t, n_j @ rot.T)
    np.testing.assert_allclose(f, g, atol=1e-9)
    q = Quantisation(distance_step=0.01)
    # keys agree except where a feature sits within rounding of a cell border
    assert np.mean(quantise(f, q) == quantise(g, q)) > 0.99
    assert np.all((f[:, 1:] >= 0) & (f[:, 1:] <= np.pi))


def test_features_of_a_known_pair() -> None:
    f = point_pair_features(
        np.array([[0.0, 0, 0]]),
        np.array([[0.0, 0, 1]]),
        np.array([[0.1, 0, 0]]),
        np.array([[1.0, 0, 0]]),
    )
    np.testing.assert_allclose(f[0], [0.1, np.pi / 2, 0.0, np.pi / 2], atol=1e-12)


def test_rotations_to_x() -> None:
    rng = np.random.default_rng(1)
    n = rng.normal(size=(200, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    n = np.vstack([n, [[1.0, 0, 0], [-1.0, 0, 0]]])
    r = rotations_to_x(n)
    np.testing.assert_allclose(
        np.einsum("mab,mb->ma", r, n), np.tile([1.0, 0, 0], (len(n), 1)), atol=1e-9
    )
    np.testing.assert_allclose(
        r @ np.transpose(r, (0, 2, 1)), np.tile(np.eye(3), (len(n), 1, 1)), atol=1e-9
    )
    assert np.allclose(np.linalg.det(r), 1.0)


def test_local_transformation_maps_a_model_pair_onto_the_scene_pair() -> None:
    rng = np.random.default_rng(2)
    m_r, n_r, m_i, _ = _random_pairs(rng, 50)
    rot = Rotation.random(random_state=11).as_matrix()
    t = rng.uniform(-1, 1, 3)
    s_r, s_nr, s_i = m_r @ rot.T + t, n_r @ rot.T, m_i @ rot.T + t
    r_m, r_s = rotations_to_x(n_r), rotations_to_x(s_nr)
    alpha = local_alpha(r_s, s_r, s_i) - local_alpha(r_m, m_r, m_i)
    c, s = np.cos(alpha), np.sin(alpha)
    rx = np.zeros((50, 3, 3))
    rx[:, 0, 0], rx[:, 1, 1], rx[:, 1, 2], rx[:, 2, 1], rx[:, 2, 2] = 1, c, -s, s, c
    r_est = np.transpose(r_s, (0, 2, 1)) @ rx @ r_m
    mapped = s_r + np.einsum("mab,mb->ma", r_est, m_i - m_r)
    np.testing.assert_allclose(mapped, s_i, atol=1e-9)
    np.testing.assert_allclose(r_est, np.tile(rot, (50, 1, 1)), atol=1e-9)


def test_pair_table_holds_every_ordered_pair_sorted() -> None:
    rng = np.random.default_rng(3)
    c = rng.uniform(0, 0.03, (10, 3))
    n = rng.normal(size=(10, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    s = Surfels(c, n, np.ones(10), np.full(10, 5), 0.01)
    q = Quantisation(distance_step=0.005)
    plain = build_pair_table(s, q, spread=False)
    assert len(plain.keys) == 90
    assert np.all(np.diff(plain.keys) >= 0)
    spread = build_pair_table(s, q)
    assert len(spread.keys) > len(plain.keys)
    start, stop = spread.lookup(plain.keys)
    assert np.all(stop > start)
