"""``toolcog detect``: JSON output on small synthetic clouds, pictures, and bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from toolcog.cli import main
from toolcog.perception.cloud import write_cloud

STICK = (0.3, 0.04, 0.025)  # box extents [m]: a flat stick with 4 x 2.5 cm end faces


def box_surface(extents: tuple[float, float, float], spacing: float = 0.0015) -> np.ndarray:
    """Points (N, 3) on the surface of a box centred at the origin."""
    half = np.asarray(extents) / 2
    faces = []
    for axis in range(3):
        a, b = [k for k in range(3) if k != axis]
        u = np.arange(-half[a], half[a] + 1e-9, spacing)
        v = np.arange(-half[b], half[b] + 1e-9, spacing)
        uu, vv = np.meshgrid(u, v)
        for sign in (-1.0, 1.0):
            p = np.zeros((uu.size, 3))
            p[:, a], p[:, b], p[:, axis] = uu.ravel(), vv.ravel(), sign * half[axis]
            faces.append(p)
    return np.vstack(faces)


@pytest.fixture(scope="module")
def stick_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("clouds") / "stick.ply"
    rng = np.random.default_rng(0)
    T = np.linalg.qr(rng.normal(size=(3, 3)))[0]  # any frame: a random rotation
    points = box_surface(STICK) @ T.T + np.array([0.4, -0.2, 0.9])
    write_cloud(path, points)  # no normals: they are estimated
    return path, T


def run_json(capsys, *argv: str) -> dict:
    assert main(["detect", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_json_candidates_on_a_cloud_without_normals(stick_file, capsys):
    path, T = stick_file
    out = run_json(capsys, "--cloud", str(path), "--template", "example:push-forward")
    assert set(out) == {"candidates", "grasps"}
    assert out["candidates"] and out["grasps"]
    ends = [np.array([0.4, -0.2, 0.9]) + s * T[:, 0] * STICK[0] / 2 for s in (-1, 1)]
    hit = False
    for c in out["candidates"]:
        p, d = np.array(c["position"]), np.array(c["direction"])
        assert abs(np.linalg.norm(d) - 1.0) < 1e-6 and 0.0 <= c["score"] <= 1.0
        for s, e in zip((-1, 1), ends, strict=True):
            hit |= bool(np.linalg.norm(p - e) < 0.015 and s * d @ T[:, 0] > np.cos(np.deg2rad(20)))
    assert hit, "no candidate on an end face pointing out of it"
    for g in out["grasps"]:
        assert abs(np.linalg.norm(g["axis"]) - 1.0) < 1e-6
        # grasps lie on the stick, in the cloud's frame
        local = (np.array(g["position"]) - np.array([0.4, -0.2, 0.9])) @ T
        assert np.all(np.abs(local) <= np.asarray(STICK) / 2 + 0.005)


def test_text_output_and_picture(stick_file, capsys, tmp_path):
    path, _ = stick_file
    picture = tmp_path / "fig3.png"
    argv = ["detect", "--cloud", str(path), "--template", "example:lift", "--picture", str(picture)]
    assert main(argv) == 0
    assert "lift candidates" in capsys.readouterr().out
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _ascii_ply(path, rows: list[str]) -> None:
    header = f"ply\nformat ascii 1.0\nelement vertex {len(rows)}\n"
    header += "property float x\nproperty float y\nproperty float z\nend_header\n"
    path.write_text(header + "".join(r + "\n" for r in rows))


def test_bad_input_is_one_line_and_exit_2(stick_file, capsys, tmp_path, monkeypatch):
    good, _ = stick_file
    monkeypatch.setenv("TOOLCOG_CACHE", str(tmp_path / "empty-cache"))
    empty, nan, garbage, text = (tmp_path / n for n in ("e.ply", "n.ply", "g.ply", "c.txt"))
    _ascii_ply(empty, [])
    _ascii_ply(nan, ["0 0 0", "nan 0 0", "0 1 0", "1 0 0"])
    garbage.write_text("this is not a point cloud\n")
    text.write_text("1 2 3\n")
    old = tmp_path / "old.json"
    old.write_text(json.dumps({"format": "toolcog-functionality-template", "version": 99}))
    cases = [
        ([str(empty), "example:push-forward"], "no points"),
        ([str(nan), "example:push-forward"], "NaN"),
        ([str(garbage), "example:push-forward"], "not a point cloud"),
        ([str(text), "example:push-forward"], "not a point cloud"),
        ([str(tmp_path / "missing.ply"), "example:push-forward"], "no such"),
        ([str(good), "juggle"], "unknown template"),
        ([str(good), "push-forward"], "toolcog learn push-forward"),
        ([str(good), str(old)], "version"),
        (["hammerr", "example:push-forward"], "no such point cloud file, nor a library object"),
    ]
    for (cloud, template), message in cases:
        assert main(["detect", "--cloud", cloud, "--template", template, "--json"]) == 2
        captured = capsys.readouterr()
        assert captured.out == ""
        assert message in captured.err and captured.err.count("\n") == 1, captured.err


@pytest.mark.slow
def test_library_object_rendered_on_the_rack(capsys):
    out = run_json(capsys, "--cloud", "stick", "--template", "example:push-forward", "--seed", "1")
    assert out["grasps"]
    # world frame: the stick hangs in front of the rack board (y about -1.05 m)
    for g in out["grasps"]:
        assert -1.1 < g["position"][1] < -0.95


def test_a_task_set_unites_its_templates(stick_file, capsys):
    path, _ = stick_file
    assert main(["detect", "--cloud", str(path), "--template", "example:pull-back"]) == 0
    out = capsys.readouterr()
    assert "example:pull-back candidates" in out.out
    assert out.err == ""  # the example hooks are curved: no flatness warning
    for name in ("pull-back", "pull-back-open", "pull-back-crook"):
        assert main(["detect", "--cloud", str(path), "--template", f"example:{name}"]) == 0
    capsys.readouterr()


def test_the_learnt_pull_is_a_hook_and_a_flat_one_is_flagged(
    stick_file, capsys, tmp_path, monkeypatch
):
    import dataclasses

    from toolcog.functionality.config import load_acquisition_config
    from toolcog.functionality.learn import acquire
    from toolcog.functionality.template import save_template, template_path
    from toolcog.sim.contact_trial import sapien_trial_scene

    monkeypatch.setenv("TOOLCOG_CACHE", str(tmp_path))
    config = load_acquisition_config()
    learnt = acquire("pull-back", config, seed=1, trials=3, scenes=sapien_trial_scene).template
    save_template(learnt, template_path("pull-back"))
    path, _ = stick_file
    assert main(["detect", "--cloud", str(path), "--template", "pull-back", "--json"]) == 0
    out = capsys.readouterr()
    assert json.loads(out.out)["candidates"] is not None
    assert out.err == ""  # the hand's hooking corner is concave: no flatness warning
    # a pull learnt with a flat face (the side of the palm, as push-sideways touches) is flagged
    side = acquire("push-sideways", config, seed=1, trials=3, scenes=sapien_trial_scene).template
    flat = tmp_path / "flat-pull.json"
    save_template(dataclasses.replace(side, task="pull-back"), flat)
    assert main(["detect", "--cloud", str(path), "--template", str(flat), "--json"]) == 0
    assert "warning: template pull-back is flat" in capsys.readouterr().err


def test_viewpoint_orients_a_single_view(capsys, tmp_path):
    from toolcog.kinematics.poses import SE3
    from toolcog.objects.library import make_object
    from toolcog.objects.sampling import cast_view, look_at_camera

    obj = make_object("frying_pan")
    cam = look_at_camera(np.zeros(3), 0.7, 0.5, 1.0, width=640, height=480)
    path = tmp_path / "pan.ply"
    write_cloud(path, cast_view(obj.mesh, SE3.identity(), cam, np.random.default_rng(3)).points)
    viewpoint = ",".join(f"{v:.6f}" for v in cam.position)
    out = run_json(
        capsys, "--cloud", str(path), "--template", "example:lift", "--viewpoint", viewpoint
    )
    region = obj.regions_for("lift")[0]
    assert any(
        region.distance(np.array([c["position"]]))[0] < 0.015
        and np.array(c["direction"]) @ region.normal > np.cos(np.deg2rad(20))
        for c in out["candidates"]
    )
    for bad in ("1,2", "a,b,c", "1,2,nan"):
        assert (
            main(["detect", "--cloud", str(path), "--template", "example:lift", "--viewpoint", bad])
            == 2
        )
        err = capsys.readouterr().err
        assert "--viewpoint" in err and err.count("\n") == 1, err
