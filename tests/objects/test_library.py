"""The procedural object library: every object builds, its true regions sit on its surface
facing out, variants are seeded, and bad names or values are refused."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from toolcog.errors import ConfigError
from toolcog.objects.library import (
    DISTRACTOR_NAMES,
    OBJECT_NAMES,
    TOOL_NAMES,
    FunctionalRegion,
    draw_variant,
    load_params,
    make_object,
)
from toolcog.objects.sampling import surface_distance


def test_library_has_the_named_objects() -> None:
    expected_tools = {"l_tool", "umbrella", "stick", "hockey_stick", "t_tool", "rake", "cane"}
    expected_tools |= {"dustpan_a", "dustpan_b", "frying_pan", "spatula"}
    assert set(TOOL_NAMES) == expected_tools
    assert set(DISTRACTOR_NAMES) == {"ball", "mug", "bottle", "box"}


@pytest.mark.parametrize("name", OBJECT_NAMES)
def test_object_builds_resting_on_the_table(name: str) -> None:
    obj = make_object(name)
    assert len(obj.mesh.faces) > 0
    assert np.all(np.isfinite(obj.mesh.vertices))
    assert obj.mesh.bounds[0, 2] == pytest.approx(0.0, abs=1e-9)
    if obj.category == "distractor":
        assert obj.regions == ()
    else:
        assert obj.regions


@pytest.mark.parametrize("name", TOOL_NAMES)
def test_regions_lie_on_the_surface_and_face_out(name: str) -> None:
    obj = make_object(name)
    for region in obj.regions:
        assert np.linalg.norm(region.normal) == pytest.approx(1.0)
        ends = np.array([region.position + offset for offset in _patch_offsets(region)])
        assert np.all(surface_distance(obj.mesh, ends) < 1.5e-3), (name, region)
        # 5 mm out along the normal is free space at least ~5 mm from the surface
        out = ends + 0.005 * region.normal
        assert np.all(surface_distance(obj.mesh, out) > 0.0035), (name, region)


def _patch_offsets(region: FunctionalRegion) -> list[np.ndarray]:
    """Offsets from a region's centre to points at 80% of its extent (its corners, the rim
    of a disc), and 0."""
    out = [np.zeros(3)]
    for a in (-0.8, 0.8):
        for b in (-0.8, 0.8):
            out.append(a * region.half_length * region.axis + b * region.half_width * region.side)
    for angle in np.linspace(0.0, 2 * np.pi, 8, endpoint=False):
        rim = np.cos(angle) * region.axis + np.sin(angle) * region.side
        out.append(0.8 * region.radius * rim)
    return out


@pytest.mark.parametrize("name", ["dustpan_a", "dustpan_b", "frying_pan", "spatula"])
def test_lift_regions_are_areas(name: str) -> None:
    (region,) = make_object(name).regions_for("lift")
    corners = np.array([region.position + o for o in _patch_offsets(region)[1:]])
    assert np.max(np.linalg.norm(corners - region.position, axis=1)) > 0.03
    assert np.all(region.distance(corners) < 1e-12)
    above = corners + 0.01 * region.normal
    np.testing.assert_allclose(region.distance(above), 0.01)


def test_disc_region_distance_grows_beyond_its_rim() -> None:
    region = make_object("frying_pan").regions_for("lift")[0]
    rim = region.position + region.radius * region.axis
    assert region.distance((rim + 0.02 * region.axis)[None])[0] == pytest.approx(0.02)
    moved = region.transformed(np.eye(3), np.array([1.0, 0.0, 0.0]))
    assert moved.radius == region.radius
    assert moved.distance((rim + np.array([1.0, 0.0, 0.0]))[None])[0] == pytest.approx(
        0.0, abs=1e-12
    )


def test_region_distance_is_to_the_segment() -> None:
    region = make_object("l_tool").regions_for("pull")[0]
    end = region.position + region.half_length * region.axis
    assert region.distance(end[None])[0] == pytest.approx(0.0, abs=1e-12)
    beyond = end + 0.01 * region.axis
    assert region.distance(beyond[None])[0] == pytest.approx(0.01)


def test_variants_are_seeded_and_differ() -> None:
    a = draw_variant("l_tool", np.random.default_rng(5))
    b = draw_variant("l_tool", np.random.default_rng(5))
    c = draw_variant("l_tool", np.random.default_rng(6))
    assert a.params == b.params
    assert a.params != c.params
    defaults = load_params("l_tool")
    for key, value in a.params.items():
        assert 0.8 * defaults[key] <= value <= 1.2 * defaults[key]


def test_unknown_object_names_the_closest() -> None:
    with pytest.raises(ConfigError, match="l_tool"):
        make_object("l_tol")


def test_unknown_or_bad_parameter_is_refused() -> None:
    with pytest.raises(ConfigError, match="short_length"):
        make_object("l_tool", {"short_lenght": 0.1})
    with pytest.raises(ConfigError, match="positive"):
        make_object("l_tool", {"width": -0.01})


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("params:\n  radius: big\n", "radius"),
        ("[1, 2", "YAML"),
        ("params:\n  radius: true\n", r"params\.radius"),
        ("params:\n  radius: 0.0\n", "greater than 0"),
        ("parms:\n  radius: 0.04\n", "did you mean 'params'"),
    ],
)
def test_bad_config_file_is_refused(tmp_path: Path, text: str, message: str) -> None:
    (tmp_path / "ball.yaml").write_text(text)
    with pytest.raises(ConfigError, match=message):
        make_object("ball", config_dir=tmp_path)


def test_missing_config_file_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot read"):
        make_object("box", config_dir=tmp_path)
