"""The functionality feature F = {F_t, F_c} from contacts (paper Sec. 4.1, eqs. 1-4).

All voxel sets are boolean masks or counts over the limb's surface voxels B
(:class:`~toolcog.functionality.limb.VoxelSet`), in the limb frame O_B.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from toolcog.errors import ToolcogError
from toolcog.functionality.limb import VoxelSet
from toolcog.functionality.objects import ObjectSpec
from toolcog.kinematics.poses import SE3, FloatArray

BoolArray = NDArray[np.bool_]


def contact_voxels(limb: VoxelSet, obj: ObjectSpec, T_limb_object: SE3, margin: float) -> BoolArray:
    """B ∩ O_j^k of eq. 1 at one instant: limb voxels the object touches (mask over B).

    A limb voxel belongs to the object voxels O when its surface point lies within
    ``margin`` [m] of the object (or inside it).
    """
    points_obj = T_limb_object.inverse().apply(limb.surface_points)
    return obj.signed_distance(points_obj) <= margin


def sphere_radius(n_contacts: float, theta: float, gamma: float, r_min: float) -> float:
    """r_N of eq. 4: ``max(theta - gamma * n_C, r_min)`` [m] (the max(0, .) is then moot)."""
    if not (theta > 0 and gamma > 0 and r_min > 0):
        raise ToolcogError(f"sphere parameters must be positive, got {theta=}, {gamma=}, {r_min=}")
    if n_contacts < 0:
        raise ToolcogError(f"contact count must be >= 0, got {n_contacts}")
    r = max(0.0, theta - gamma * n_contacts)
    return r if r > r_min else r_min


def contact_feature(limb: VoxelSet, contacted: BoolArray, radius: float) -> BoolArray:
    """F_c of eq. 3: limb voxels within ``radius`` [m] of a voxel that registered a contact.

    Args:
        limb: the limb voxels B.
        contacted: mask over B of Omega_C (voxels with at least one contact).
        radius: sphere radius r_N [m].
    """
    mask = np.asarray(contacted, dtype=bool)
    if mask.shape != (len(limb),):
        raise ToolcogError(f"contact mask must have shape ({len(limb)},), got {mask.shape}")
    if not mask.any():
        return np.zeros(len(limb), dtype=bool)
    # Sphere in voxel units around each contact voxel, as in eq. 2.
    tree = cKDTree(limb.indices[mask].astype(float))
    dist, _ = tree.query(limb.indices.astype(float), k=1)
    return dist <= radius / limb.voxel_size + 1e-9


def task_feature(displacements: ArrayLike) -> FloatArray:
    """F_t: the mean direction of the object's motion T / |T| over trials (unit (3,)).

    Args:
        displacements: (N, 3) object displacements p_tar - p_obs, in the limb frame [m].
    """
    d = np.asarray(displacements, dtype=float).reshape(-1, 3)
    norms = np.linalg.norm(d, axis=1)
    if not len(d) or np.any(norms <= 0):
        raise ToolcogError("the task feature needs at least one non-zero displacement")
    mean = np.mean(d / norms[:, None], axis=0)
    n = np.linalg.norm(mean)
    if n < 1e-9:
        raise ToolcogError("the object displacements cancel out: no task direction")
    return mean / n


class ContactAccumulator:
    """C_N of eq. 1 as counts: how many contact samples each limb voxel registered."""

    def __init__(self, limb: VoxelSet) -> None:
        self.limb = limb
        self.counts = np.zeros(len(limb), dtype=np.int64)

    def add(self, contacted: BoolArray) -> None:
        """Add one sample's contact mask B ∩ O_j^k (a boolean mask over B)."""
        mask = np.asarray(contacted)
        if mask.shape != self.counts.shape:
            raise ToolcogError(
                f"contact mask must have shape {self.counts.shape} (one entry per limb voxel), "
                f"got {mask.shape}"
            )
        if mask.dtype != np.bool_:
            raise ToolcogError(f"contact mask must be boolean, got dtype {mask.dtype}")
        self.counts += mask

    @property
    def n_contacts(self) -> int:
        """n_C of eq. 4: the sum of the accumulated counts."""
        return int(self.counts.sum())

    @property
    def contacted(self) -> BoolArray:
        """Omega_C: voxels that registered at least one contact."""
        return self.counts > 0

    def feature(self, theta: float, gamma: float, r_min: float) -> tuple[BoolArray, float]:
        """F_c (eq. 3) with the radius r_N (eq. 4) for the contacts so far."""
        radius = sphere_radius(self.n_contacts, theta, gamma, r_min)
        return contact_feature(self.limb, self.contacted, radius), radius


def voxel_iou(a: ArrayLike, b: ArrayLike) -> float:
    """Intersection over union of two voxel index sets (n, 3) and (m, 3)."""
    sa = {tuple(int(v) for v in row) for row in np.asarray(a).reshape(-1, 3)}
    sb = {tuple(int(v) for v in row) for row in np.asarray(b).reshape(-1, 3)}
    union = sa | sb
    return len(sa & sb) / len(union) if union else 1.0
