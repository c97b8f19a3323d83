"""Asking the sim service: load a scene, describe the loaded one, read the truth."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from toolcog.messages import Keys
from toolcog.messages.sim import LoadScene, SceneInfo, Truth, TruthRequest
from toolcog_services.ask import ask
from toolcog_services.bus import Bus

#: A world takes 10-40 s to build on two cores.
LOAD_TIMEOUT_S = 180.0


def load_scene(
    bus: Bus,
    keys: Keys,
    scene: Mapping[str, Any],
    seed: int = 0,
    depth_noise: float = 0.001,
    robot: str | None = None,
    timeout_s: float = LOAD_TIMEOUT_S,
) -> SceneInfo:
    """Build the world of ``scene`` (a scene file's mapping) in the sim; its SceneInfo.
    ServiceError with the sim's reason when it refuses or does not answer."""
    request = LoadScene(scene=dict(scene), seed=seed, depth_noise=depth_noise, robot=robot)
    return ask(bus, keys.sim_scene, request, SceneInfo, timeout_s=timeout_s)


def scene_info(bus: Bus, keys: Keys, timeout_s: float = 10.0) -> SceneInfo:
    """The loaded scene's SceneInfo (ServiceError when none is loaded)."""
    return ask(bus, keys.sim_scene, None, SceneInfo, timeout_s=timeout_s)


def truth(
    bus: Bus, keys: Keys, points: Mapping[str, ArrayLike] | None = None, timeout_s: float = 10.0
) -> Truth:
    """The simulator's truth now (tests and reports only); ``points``: label -> a point
    (3,) [m] whose nearest rack object's name is wanted in ``Truth.names``."""
    asked = {k: tuple(float(v) for v in np.ravel(p)) for k, p in (points or {}).items()}
    request = TruthRequest(points=asked)  # type: ignore[arg-type]
    return ask(bus, keys.sim_truth, request, Truth, timeout_s=timeout_s)
