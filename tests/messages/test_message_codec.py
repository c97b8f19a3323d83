"""The message envelope and array codec: round trips, and every refusal with its reason."""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest

from toolcog.messages import MessageError, decode, encode, peek_type
from toolcog.messages.arrays import ArrayCodecError, ArraySpec, from_wire, to_wire
from toolcog.messages.augmentation import Plan, SolveRequest, ToolSpec
from toolcog.messages.common import ErrorReport, Health, HealthRequest
from toolcog.messages.sensors import RgbdFrame


def frame(h: int = 4, w: int = 5) -> RgbdFrame:
    rng = np.random.default_rng(1)
    return RgbdFrame(
        camera="head",
        stamp_s=1.5,
        seq=3,
        rgb=rng.integers(0, 255, (h, w, 3), dtype=np.uint8),
        depth=rng.random((h, w), dtype=np.float32),
        K=np.array([[500.0, 0, 2], [0, 500.0, 2], [0, 0, 1]]),
        T_world_camera=np.eye(4),
    )


def split(payload: bytes) -> tuple[dict, bytes]:
    (length,) = struct.unpack_from("<I", payload, 4)
    return json.loads(payload[8 : 8 + length]), payload[8 + length :]


def join(header: dict, data: bytes) -> bytes:
    text = json.dumps(header).encode()
    return b"TCM1" + struct.pack("<I", len(text)) + text + data


def test_rgbd_frame_round_trip_keeps_every_value() -> None:
    original = frame()
    decoded = decode(encode(original), RgbdFrame)
    for name in ("rgb", "depth", "K", "T_world_camera"):
        np.testing.assert_array_equal(getattr(decoded, name), getattr(original, name))
        assert getattr(decoded, name).dtype == getattr(original, name).dtype
    assert (decoded.camera, decoded.stamp_s, decoded.seq) == ("head", 1.5, 3)


def test_arrays_travel_as_raw_little_endian_bytes() -> None:
    original = frame()
    header, data = split(encode(original))
    entry = header["arrays"]["depth"]
    assert entry["dtype"] == "<f4" and entry["shape"] == [4, 5]
    raw = data[entry["offset"] : entry["offset"] + entry["nbytes"]]
    assert raw == original.depth.astype("<f4").tobytes()


def test_big_endian_input_is_sent_little_endian() -> None:
    values = np.arange(6, dtype=">f8").reshape(2, 3)
    entry, data = to_wire(values, 0)
    assert entry["dtype"] == "<f8"
    np.testing.assert_array_equal(from_wire("x", entry, memoryview(data)), values)


@pytest.mark.parametrize(
    "array",
    [np.array([object(), 1], dtype=object), np.array(["a", "b"]), np.zeros(2, dtype="V4")],
)
def test_codec_refuses_object_string_and_void_dtypes(array: np.ndarray) -> None:
    with pytest.raises(ArrayCodecError, match="cannot travel"):
        to_wire(array, 0)


def test_size_that_does_not_match_the_shape_is_rejected() -> None:
    header, data = split(encode(frame()))
    header["arrays"]["T_world_camera"]["shape"] = [4, 3]
    with pytest.raises(MessageError, match="do not hold shape"):
        decode(join(header, data), RgbdFrame)


def test_truncated_data_is_rejected_not_half_read() -> None:
    payload = encode(frame())
    with pytest.raises(MessageError, match="past the end"):
        decode(payload[:-8], RgbdFrame)


def test_stray_bytes_after_the_arrays_are_rejected() -> None:
    with pytest.raises(MessageError, match="data section"):
        decode(encode(frame()) + b"\0", RgbdFrame)


def test_shape_against_the_spec_is_checked() -> None:
    header, data = split(encode(frame()))
    # a consistent array of the wrong shape: K as (9,) instead of (3, 3)
    header["arrays"]["K"]["shape"] = [9]
    with pytest.raises(MessageError, match=r"shape \(9,\) is not \(3, 3\)"):
        decode(join(header, data), RgbdFrame)


def test_rgb_and_depth_must_have_the_same_size() -> None:
    with pytest.raises(ValueError, match="differ in size"):
        RgbdFrame(
            camera="c",
            stamp_s=0.0,
            seq=0,
            rgb=np.zeros((4, 5, 3), np.uint8),
            depth=np.zeros((4, 6), np.float32),
            K=np.eye(3),
            T_world_camera=np.eye(4),
        )


def test_big_endian_on_the_wire_is_rejected() -> None:
    header, data = split(encode(frame()))
    header["arrays"]["depth"]["dtype"] = ">f4"
    with pytest.raises(MessageError, match="big-endian"):
        decode(join(header, data), RgbdFrame)


def test_object_dtype_on_the_wire_is_rejected() -> None:
    header, data = split(encode(frame()))
    header["arrays"]["depth"]["dtype"] = "|O"
    with pytest.raises(MessageError, match="not allowed"):
        decode(join(header, data), RgbdFrame)


def request() -> SolveRequest:
    return SolveRequest(
        task={"object": {"position": [0.8, -0.2], "radius": 0.04}, "target": [0.5, 0.0]},
        tools=[ToolSpec(name="a", data={"outline": [[0, 0], [1, 0], [0, 1]]})],
        nsim=10,
        seed=2,
    )


def test_request_round_trip() -> None:
    original = request()
    assert decode(encode(original), SolveRequest) == original
    assert peek_type(encode(original)) == ("SolveRequest", 2)


def test_version_1_requests_are_still_read_without_a_deadline() -> None:
    header, data = split(encode(request()))
    header["version"] = 1
    del header["body"]["timeout_s"]
    old = decode(join(header, data), SolveRequest)
    assert old == request().model_copy(update={"request_id": old.request_id})
    assert old.timeout_s is None


def test_a_version_1_request_may_not_hold_a_later_field() -> None:
    header, data = split(encode(request().model_copy(update={"timeout_s": 5.0})))
    header["version"] = 1
    with pytest.raises(MessageError, match="version 1 has no field timeout_s"):
        decode(join(header, data), SolveRequest)


def test_deadline_must_be_positive() -> None:
    header, data = split(encode(request()))
    header["body"]["timeout_s"] = 0
    with pytest.raises(MessageError, match="timeout_s"):
        decode(join(header, data), SolveRequest)


def test_nsim_is_capped() -> None:
    header, data = split(encode(request()))
    header["body"]["nsim"] = 400_000
    with pytest.raises(MessageError, match="nsim: Input should be less than or equal to 200000"):
        decode(join(header, data), SolveRequest)


@pytest.mark.parametrize(
    ("header", "reason"),
    [(b"[" * 100_000, "nested too deeply"), (b'{"a": ' + b"1" * 5000 + b"}", "unreadable value")],
)
def test_pathological_headers_are_rejected_with_a_reason(header: bytes, reason: str) -> None:
    payload = b"TCM1" + struct.pack("<I", len(header)) + header
    with pytest.raises(MessageError, match=reason):
        decode(payload, SolveRequest)


def test_unknown_version_is_rejected_with_the_versions_known() -> None:
    header, data = split(encode(request()))
    header["version"] = 7
    with pytest.raises(
        MessageError, match=r"version 7 is not supported \(this build reads \[1, 2\]\)"
    ):
        decode(join(header, data), SolveRequest)


def test_unexpected_type_is_rejected() -> None:
    with pytest.raises(MessageError, match="expected a SolveRequest message, got 'HealthRequest'"):
        decode(encode(HealthRequest()), SolveRequest)


def test_unknown_type_is_rejected() -> None:
    header, data = split(encode(request()))
    header["type"] = "Nonsense"
    with pytest.raises(MessageError, match="unknown message type 'Nonsense'"):
        decode(join(header, data))


@pytest.mark.parametrize(
    ("change", "reason"),
    [
        ({"nsim": 0}, "nsim"),
        ({"method": "greedy"}, "unknown method 'greedy': use one of mcts, exhaustive, template"),
        ({"tools": []}, "tools"),
        ({"surprise": 1}, "surprise"),
    ],
)
def test_schema_violations_name_the_field(change: dict, reason: str) -> None:
    header, data = split(encode(request()))
    header["body"].update(change)
    with pytest.raises(MessageError, match=reason):
        decode(join(header, data), SolveRequest)


def test_repeated_tool_names_are_rejected() -> None:
    tool = ToolSpec(name="a", data={})
    with pytest.raises(ValueError, match="unique"):
        SolveRequest(task={}, tools=[tool, tool])


def test_nan_in_the_header_is_rejected() -> None:
    payload = encode(request()).replace(b"-0.2", b"NaN ")
    with pytest.raises(MessageError, match="non-finite"):
        decode(payload, SolveRequest)


def test_overflowing_number_in_the_header_is_rejected() -> None:
    payload = encode(request()).replace(b"-0.2", b"1e999")
    with pytest.raises(MessageError, match="non-finite"):
        decode(payload, SolveRequest)


def test_nan_cannot_be_encoded() -> None:
    bad = SolveRequest(task={"target": [float("nan"), 0.0]}, tools=[ToolSpec(name="a", data={})])
    with pytest.raises(MessageError, match="NaN"):
        encode(bad)


@pytest.mark.parametrize(
    ("payload", "reason"),
    [
        (b"", "too short"),
        (b"hello world!", "does not start with"),
        (b"TCM1" + struct.pack("<I", 1000) + b"{}", "does not fit"),
        (b"TCM1" + struct.pack("<I", 3) + b"{x}", "not UTF-8 JSON"),
        (b"TCM1" + struct.pack("<I", 2) + b"[]", "exactly type, version, body, arrays"),
    ],
)
def test_garbage_is_rejected_with_a_reason(payload: bytes, reason: str) -> None:
    with pytest.raises(MessageError, match=reason):
        decode(payload, SolveRequest)


def test_error_report_and_health_round_trip() -> None:
    report = ErrorReport(service="s", instance="i", key="k", reason="r", stamp_s=1.0)
    assert decode(encode(report), ErrorReport) == report
    health = Health(
        service="s",
        instance="i",
        pid=1,
        host="h",
        version="0",
        uptime_s=0.5,
        handled=1,
        rejected=2,
        answers=["a"],
        publishes=["b"],
    )
    assert decode(encode(health), Health) == health


def test_plan_needs_its_fields() -> None:
    with pytest.raises(MessageError, match="best_tool"):
        header, data = split(encode(HealthRequest()))
        header["type"] = "Plan"
        decode(join(header, data), Plan)


def test_array_spec_wildcards() -> None:
    spec = ArraySpec("u1", (None, None, 3))
    spec.check("rgb", np.zeros((2, 7, 3), np.uint8))
    with pytest.raises(ArrayCodecError, match="shape"):
        spec.check("rgb", np.zeros((2, 7, 4), np.uint8))
    with pytest.raises(ArrayCodecError, match="dtype"):
        spec.check("rgb", np.zeros((2, 7, 3), np.float32))


def test_a_version_1_robot_solve_request_is_read_without_rack_bodies() -> None:
    from toolcog.messages.tooluse import RobotSolveRequest

    body = {"label": "rack1", "points": [[0.0, 0.0, 0.0]] * 10}
    new = RobotSolveRequest(task={}, tools=[{"label": "rack0"}], motion="push", rack=[body])
    assert peek_type(encode(new)) == ("RobotSolveRequest", 2)
    assert decode(encode(new), RobotSolveRequest).rack == [body]
    header, data = split(encode(new))
    header["version"] = 1
    with pytest.raises(MessageError, match="version 1 has no field rack"):
        decode(join(header, data), RobotSolveRequest)
    del header["body"]["rack"]
    assert decode(join(header, data), RobotSolveRequest).rack == []
