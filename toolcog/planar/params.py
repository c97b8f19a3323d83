"""Parameters of the planar augmentation problem (reward, sweep checks, via points, search)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, FiniteFloat

from toolcog.config import load_model
from toolcog.limits import MAX_VIA_DISTANCE, MIN_SWEEP_STEP_M


@dataclass(frozen=True)
class PlanarParams:
    """Reward and search settings; defaults are those of ``config/planar/params.yaml``.

    c2: constant of a feasible reward, eq. 16 (c1 normalises det(JJ^T) by its maximum over
        the arm's configurations, so c1 L lies in [0, 1]).
    beta: weight of the via-point pose and joint changes of eq. 23 [1/m^2 and 1/rad^2].
    via_distance: d_1 of eq. 22 (via points at d_1 (r_obj + r_obs) from the obstacle).
    sweep_step: spacing [m] of the object positions at which a push is checked.
    contact_tolerance: how far [m] the tool may overlap the object's outline at the contact.
    exploration: UCT constant Cp (UCB1 with sqrt(2) as in the authors' planner).
    template_face_min / template_face_max: the hand-shape template of the baseline [30]: a
        flat face between convex corners whose length [m] lies in this range.
    """

    c2: float = 0.01
    beta: float = 0.05
    via_distance: float = 1.3
    sweep_step: float = 0.02
    contact_tolerance: float = 0.002
    exploration: float = math.sqrt(2.0)
    template_face_min: float = 0.02
    template_face_max: float = 0.06


class _ParamsFile(BaseModel):
    model_config = ConfigDict(extra="forbid")
    c2: FiniteFloat = Field(default=PlanarParams.c2, gt=0.0)
    beta: FiniteFloat = Field(default=PlanarParams.beta, ge=0.0)
    via_distance: FiniteFloat = Field(
        default=PlanarParams.via_distance, gt=1.0, le=MAX_VIA_DISTANCE
    )
    sweep_step: FiniteFloat = Field(default=PlanarParams.sweep_step, ge=MIN_SWEEP_STEP_M)
    contact_tolerance: FiniteFloat = Field(default=PlanarParams.contact_tolerance, ge=0.0)
    exploration: FiniteFloat = Field(default=PlanarParams.exploration, ge=0.0)
    template_face_min: FiniteFloat = Field(default=PlanarParams.template_face_min, ge=0.0)
    template_face_max: FiniteFloat = Field(default=PlanarParams.template_face_max, gt=0.0)


def load_params(path: str | Path) -> PlanarParams:
    """Read a params YAML file; absent keys keep their defaults."""
    return PlanarParams(**load_model(_ParamsFile, path).model_dump())
