"""``toolcog detect``: functionality and grasp candidates on a point cloud (Sec. 4.2).

``--cloud`` is a point cloud file (.ply, .pcd, .xyz, .pts; normals estimated when it has
none), or the name of a library object (``l_tool``, ``umbrella``, …), which is hung on the
rack in SAPIEN (placement drawn from ``--seed``), seen by the two rack cameras with depth
noise (each view's normals facing its camera) and segmented from the rack; its output is
then in the world frame.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "detect",
        help="find functionality and grasp candidates on a point cloud",
        description="Match a functionality template on a point cloud (PPF voting over voxel "
        "surfels) and list the functionality candidates and grasp candidates, in the cloud's "
        "frame. --cloud may be a library object name, rendered on the rack in simulation. The "
        "example templates and the matching parameters were tuned on that same object library, "
        "so its results there are not a measure on unseen objects.",
    )
    parser.add_argument(
        "--cloud", required=True, help="point cloud file, or a library object name (e.g. l_tool)"
    )
    parser.add_argument(
        "--template",
        required=True,
        help="push-forward, push-sideways, pull-back or lift (learnt, from the cache), "
        "example:TASK (the synthetic template set of a task, e.g. example:pull-back), "
        "example:NAME (one synthetic template), or a template .json file",
    )
    parser.add_argument(
        "--viewpoint",
        default=None,
        metavar="X,Y,Z",
        help="the camera centre [m] in the cloud's frame, for a single view without normals "
        "(estimated normals are turned towards it); without it, and without normals in the "
        "file, the cloud is matched from both sides of its surface",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument("--picture", type=Path, default=None, help="write a Fig. 3-style PNG")
    parser.add_argument("--seed", type=int, default=0, help="seed of a rendered object (default 0)")
    parser.add_argument(
        "--depth-noise",
        type=float,
        default=0.001,
        help="depth noise of a rendered object [m] (default 0.001)",
    )
    parser.set_defaults(handler=run)


def _rendered(name: str, seed: int, depth_noise: float) -> dict[str, Any]:
    import numpy as np

    from toolcog.objects.library import make_object
    from toolcog.perception.rack import perceive_rack_tool
    from toolcog.sim.object_scene import render_rack_object

    views, _ = render_rack_object(make_object(name), np.random.default_rng(seed), depth_noise)
    rack = perceive_rack_tool(views)
    return {
        "points": rack.tool_points,
        "normals": rack.tool_normals,
        "viewpoint": None,
        "scene": rack.points,
    }


def parse_viewpoint(text: str | None) -> Any:
    """``--viewpoint X,Y,Z`` as a (3,) array [m], None when not given; ToolcogError when it
    is not three finite numbers."""
    import numpy as np

    from toolcog.errors import ToolcogError

    if text is None:
        return None
    try:
        values = np.array([float(v) for v in text.split(",")])
    except ValueError:
        values = np.zeros(0)
    if values.shape != (3,) or not np.all(np.isfinite(values)):
        raise ToolcogError(
            f"--viewpoint must be three finite numbers X,Y,Z in metres, got {text!r}"
        )
    return values


def names_a_file(cloud: str) -> bool:
    """Whether ``--cloud`` names a file (it exists, or has a suffix) rather than an object."""
    return Path(cloud).exists() or bool(Path(cloud).suffix)


def load_input(cloud: str, seed: int, depth_noise: float) -> dict[str, Any]:
    """The tool cloud to detect on: a file's points (and normals), or a rendered object's
    segmented points with the camera as viewpoint."""
    from toolcog.config import did_you_mean
    from toolcog.errors import ToolcogError
    from toolcog.objects.library import OBJECT_NAMES
    from toolcog.perception.cloud import check_tool_cloud, read_cloud

    path = Path(cloud)
    if names_a_file(cloud):
        points, normals, _ = read_cloud(path)
        check_tool_cloud(points, str(path))
        return {"points": points, "normals": normals, "viewpoint": None, "scene": None}
    if cloud in OBJECT_NAMES:
        if not (depth_noise >= 0 and depth_noise < 0.05):
            raise ToolcogError(f"--depth-noise must be in [0, 0.05) m, got {depth_noise}")
        return _rendered(cloud, seed, depth_noise)
    hint = did_you_mean(cloud, OBJECT_NAMES, "objects")
    raise ToolcogError(f"{cloud}: no such point cloud file, nor a library object{hint}")


def run(args: argparse.Namespace) -> int:
    from toolcog.limits import check_output_file, check_seed
    from toolcog.perception.detect import DetectParams, detect
    from toolcog.perception.from_acquisition import load_surface_templates

    check_seed(args.seed, "--seed")
    viewpoint = parse_viewpoint(args.viewpoint)
    if args.picture is not None:
        check_output_file("--picture", args.picture)
    # a file is read and checked first (cheap); a library object is rendered (seconds) only
    # once the templates are known to be good
    data = load_input(args.cloud, args.seed, args.depth_noise) if names_a_file(args.cloud) else None
    templates = load_surface_templates(args.template)
    template = templates[0]
    if template.name.startswith("pull") and all(t.is_flat() for t in templates):
        # the Panda hand has no curled fingers: what it learnt to pull with is a flat face
        print(
            f"warning: template {template.name} is flat, so it fits any flat or gently "
            "curved face, hook or not; example:pull-back matches hook shapes",
            file=sys.stderr,
        )
    if data is None:
        data = load_input(args.cloud, args.seed, args.depth_noise)
    if viewpoint is not None:
        data["viewpoint"] = viewpoint
    result = detect(
        data["points"], data["normals"], templates, DetectParams(viewpoint=data["viewpoint"])
    )
    if args.picture is not None:
        from toolcog.perception.figures import save_detection_figure

        save_detection_figure(
            args.picture,
            data["points"],
            result,
            template,
            scene_points=data["scene"],
            normals=data["normals"],
            viewpoint=data["viewpoint"],
            title=f"{args.cloud} / {args.template}",
        )
    if args.json:
        print(json.dumps(result.to_json()))
        return 0
    print(
        f"{args.cloud}: {len(result.candidates)} {args.template} candidates, "
        f"{len(result.grasps)} grasp candidates"
    )
    for c in result.candidates[:10]:
        p, d = c.position, c.direction
        print(
            f"  score {c.score:.2f} at ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m, "
            f"direction ({d[0]:.2f}, {d[1]:.2f}, {d[2]:.2f}), {c.template}"
        )
    if args.picture is not None:
        print(f"picture: {args.picture}")
    return 0
