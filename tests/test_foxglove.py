"""Foxglove for real (tracker issue 15): ``exo run --mcap`` read by independent readers (the
``mcap`` package with CRCs checked, the ``protobuf`` package decoding every channel from the
file's own schemas), the arm's ``foxglove.FrameTransforms`` and ``foxglove.SceneUpdate``, log
times from the wall clock, a WebSocket client on loopback decoding ``exo run --live``, the JSON
encoding still readable, a full disk that keeps the run's result, corrupt files naming the
chunk, and ``exo foxglove-layout``."""

from __future__ import annotations

import base64
import json
import os
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

import exo
import numpy as np
import pytest
from exo.cli import layout_text, main
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader
from mcap_decode import STEP_TOPICS, Decoders, to_dict

ROOT = Path(__file__).resolve().parent.parent


def bitwise_equal(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.ascontiguousarray(a, dtype=np.float64), np.ascontiguousarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


@pytest.fixture(scope="module")
def run_mcap(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("fox")
    path = d / "run.mcap"
    args = ["run", "--scenario", "periodic", "--duration", "1.5", "--out", str(d / "out"), "--quiet"]
    assert main([*args, "--mcap", str(path)]) == 0
    return path


def test_exo_run_mcap_reads_with_independent_readers(run_mcap) -> None:
    decode = Decoders()
    by_topic: dict[str, list[tuple[object, dict]]] = {}
    schemas: dict[str, str] = {}
    with open(run_mcap, "rb") as f:
        for schema, channel, msg in make_reader(f, validate_crcs=True).iter_messages():
            data = decode(schema, channel, msg)
            by_topic.setdefault(channel.topic, []).append((msg, data))
            schemas[channel.topic] = schema.name
    n = len(by_topic["/exo/joint_state"])
    assert n == 1500
    for topic in STEP_TOPICS:
        assert len(by_topic[topic]) == n, topic
    assert schemas["/tf"] == "foxglove.FrameTransforms"
    assert schemas["/exo/scene"] == "foxglove.SceneUpdate"
    assert schemas["/exo/joint_state"] == "exo.JointState"
    # /tf at 100 Hz: 150 messages of 4 transforms base → SR → SP → EP → WY.
    tf = by_topic["/tf"]
    assert len(tf) == 150
    first = tf[0][1]["transforms"]
    assert [t["child_frame_id"] for t in first] == ["SR", "SP", "EP", "WY"]
    assert first[0]["parent_frame_id"] == "exo_base"
    for t in first:
        r = t["rotation"]
        assert abs(r["x"] ** 2 + r["y"] ** 2 + r["z"] ** 2 + r["w"] ** 2 - 1) < 1e-12
    # The scene: one entity per link with a sphere at the joint.
    entities = by_topic["/exo/scene"][0][1]["entities"]
    assert [e["frame_id"] for e in entities] == ["SR", "SP", "EP", "WY"]
    assert all(len(e["spheres"]) == 1 and e["frame_locked"] for e in entities)
    assert sum(len(e["cylinders"]) for e in entities) >= 3
    # Log times: the wall clock at the run's start plus t, within a minute of now.
    now = time.time()
    for topic, msgs in by_topic.items():
        for msg, _ in msgs[:1] + msgs[-1:]:
            assert abs(msg.log_time / 1e9 - now) < 60, topic
    # The transforms' stamps are their log times.
    stamp = tf[3][1]["transforms"][0]["timestamp"]
    assert stamp["seconds"] * 10**9 + stamp["nanos"] == tf[3][0].log_time  # google.protobuf.Timestamp
    # A Plot path /exo/joint_state.q.SR reads the first joint, bit for bit as exo.read_mcap.
    back = exo.read_mcap(run_mcap)
    q_sr = np.array([d["q"]["SR"] for _, d in by_topic["/exo/joint_state"]])
    assert bitwise_equal(q_sr, back.q[:, 0])
    assert back.meta["mcap_metadata"]["encoding"] == "protobuf"


def test_a_device_loops_recorder_draws_the_arm_it_is_given(tmp_path) -> None:
    """McapRecorder(arm=...): a device loop's log shows the arm in 3D, frames named by its joints,
    transforms at 100 Hz from the logged q; joint_names default to the arm's, other ones are refused."""
    arm = exo.ArmModel.from_urdf(ROOT / "tests" / "data" / "urdf" / "arm7_rpy.urdf")
    path = tmp_path / "device.mcap"
    with exo.McapRecorder(path, arm=arm) as rec:
        for k in range(250):
            rec.log(k * 1e-3, q=np.full(7, 0.2 * np.sin(k * 1e-2)), tau=np.zeros(7))
    decode = Decoders()
    by_topic: dict[str, list[dict]] = {}
    with open(path, "rb") as f:
        for schema, channel, msg in make_reader(f, validate_crcs=True).iter_messages():
            by_topic.setdefault(channel.topic, []).append(decode(schema, channel, msg))
    assert len(by_topic["/exo/joint_state"]) == 250 and len(by_topic["/tf"]) == 25
    assert [t["child_frame_id"] for t in by_topic["/tf"][0]["transforms"]] == arm.joint_names
    assert [e["frame_id"] for e in by_topic["/exo/scene"][0]["entities"]] == arm.joint_names
    with pytest.raises(exo.ValidationError, match="joint_names: expected the arm's"):
        exo.McapRecorder(tmp_path / "other.mcap", joint_names=["a"] * 7, arm=arm)
    with pytest.raises(exo.ValidationError, match="arm: expected an exo.ArmModel"):
        exo.McapRecorder(tmp_path / "other.mcap", arm="arm7_rpy.urdf")
    assert not (tmp_path / "other.mcap").exists()  # refused before anything is written


def test_protobuf_is_smaller_than_json_and_both_read_back(tmp_path) -> None:
    arm = exo.ArmModel()
    res = {}
    for enc in ("protobuf", "json"):
        p = tmp_path / f"{enc}.mcap"
        rec = exo.McapRecorder(p, encoding=enc)
        res[enc] = (exo.simulate(arm, "rbfnn_dob", duration=1.0, record=rec), p)
    (a, pa), (b, pb) = res["protobuf"], res["json"]
    ra, rb = exo.read_mcap(pa), exo.read_mcap(pb)
    for name in ("q", "qd", "tau", "z", "network_output", "weight_norm", "disturbance_estimate"):
        assert bitwise_equal(getattr(ra, name), getattr(a, name)), name
        assert bitwise_equal(getattr(rb, name), getattr(b, name)), name
    assert rb.meta["mcap_metadata"]["encoding"] == "json"
    with open(pb, "rb") as f:
        encodings = {c.topic: c.message_encoding for _, c, _ in make_reader(f).iter_messages()}
    assert encodings["/tf"] == "json" and encodings["/exo/joint_state"] == "json"
    assert pa.stat().st_size < pb.stat().st_size
    with pytest.raises(exo.ValidationError, match="encoding: expected"):
        exo.McapRecorder(tmp_path / "x.mcap", encoding="cbor")


#: Runs in a child process whose files may grow to 64 kB only (RLIMIT_FSIZE; SIGXFSZ ignored), so
#: the recording's writes fail part-way through the run (EFBIG), as on a disk that fills up.
LIMITED = """
import json, resource, signal, sys, warnings
import numpy as np
import exo
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (65536, 65536))
arm = exo.ArmModel()
with warnings.catch_warnings(record=True) as w:
    warnings.simplefilter("always")
    res = exo.simulate(arm, "pid", duration=3.0, record=sys.argv[1] + "/sim.mcap")
plain = exo.simulate(arm, "pid", duration=3.0)
out = {
    "warnings": [(c.category.__name__, str(c.message)) for c in w],
    "steps": len(res.t),
    "ok": res.ok,
    "same": bool(np.array_equal(res.q, plain.q)),
    "meta": res.meta.get("recording_error"),
}
rec = exo.McapRecorder(sys.argv[1] + "/device.mcap")
try:
    for k in range(20000):
        rec.log(k * 1e-3, q=np.full(4, k * 1e-3), qd=np.zeros(4))
    rec.close()
    out["device"] = None
except exo.RecordingError as e:
    out["device"] = [type(e).__name__, isinstance(e, OSError), str(e)]
print(json.dumps(out))
"""


def test_a_write_error_mid_run_keeps_the_result_and_says_the_recording_stopped(tmp_path) -> None:
    pytest.importorskip("resource")
    r = subprocess.run(
        [sys.executable, "-c", LIMITED, str(tmp_path)], capture_output=True, text=True, timeout=300
    )
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["ok"] and out["steps"] == 3000 and out["same"], out
    ((kind, message),) = out["warnings"]
    assert kind == "RecordingWarning" and "recording stopped" in message and "File too large" in message
    assert "File too large" in out["meta"]
    # The file keeps what was written before the error.
    back = exo.read_mcap(tmp_path / "sim.mcap")
    assert back.t.size >= 100 and back.status == "truncated"
    name, is_os_error, message = out["device"]
    assert name == "RecordingError" and is_os_error and "device.mcap" in message


def test_a_full_disk_is_named() -> None:
    if not os.path.exists("/dev/full"):
        pytest.skip("needs /dev/full (Linux)")
    with pytest.raises(exo.RecordingError, match="no space left on device") as e:
        exo.McapRecorder("/dev/full")
    assert isinstance(e.value, OSError) and isinstance(e.value, exo.ExoError)
    with pytest.raises(exo.RecordingError, match="no space left on device"):
        exo.simulate(exo.ArmModel(), "pid", duration=0.1, record="/dev/full")


def test_a_corrupt_chunk_is_an_error_naming_it(run_mcap, tmp_path) -> None:
    data = bytearray(run_mcap.read_bytes())
    with open(run_mcap, "rb") as f:
        chunk = make_reader(f).get_summary().chunk_indexes[1]
    # A bit in the middle of the second chunk's compressed records.
    data[chunk.chunk_start_offset + chunk.chunk_length // 2] ^= 0x10
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(exo.ValidationError, match="chunk") as e:
        exo.read_mcap(bad)
    assert str(chunk.chunk_start_offset) in str(e.value), str(e.value)


def test_foxglove_layout_command_writes_the_shipped_layout(tmp_path, capsys) -> None:
    docs = (ROOT / "docs" / "foxglove-layout.json").read_text(encoding="utf-8")
    assert layout_text() == docs, (
        "docs/foxglove-layout.json is a copy of python/exo/data/foxglove-layout.json"
    )
    out = tmp_path / "layout.json"
    assert main(["foxglove-layout", "--out", str(out)]) == 0
    assert out.read_text(encoding="utf-8") == docs
    json.loads(docs)
    capsys.readouterr()
    assert main(["foxglove-layout"]) == 0
    assert capsys.readouterr().out == docs
    assert main(["foxglove-layout", "--out", str(tmp_path / "no" / "x.json")]) == 2


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_a_websocket_client_decodes_joint_states_of_exo_run_live(tmp_path) -> None:
    ws_client = pytest.importorskip("websockets.sync.client")
    port = _free_port()
    cmd = [sys.executable, "-m", "exo.cli", "run", "--scenario", "periodic", "--duration", "20"]
    cmd += ["--out", str(tmp_path / "out"), "--quiet", "--live", "--live-port", str(port), "--real-time"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60
        ws = None
        while ws is None:
            try:
                ws = ws_client.connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.websocket.v1"])
            except OSError:
                assert proc.poll() is None, proc.stderr.read().decode() if proc.stderr else ""
                assert time.monotonic() < deadline, "the live server did not start"
                time.sleep(0.1)
        with ws:
            assert ws.subprotocol == "foxglove.websocket.v1"
            assert json.loads(ws.recv(timeout=30))["op"] == "serverInfo"
            channel = None
            while channel is None:
                m = json.loads(ws.recv(timeout=30))
                assert m["op"] == "advertise"
                for c in m["channels"]:
                    if c["topic"] == "/exo/joint_state":
                        channel = c
            assert channel["encoding"] == "protobuf" and channel["schemaEncoding"] == "protobuf"
            pool = descriptor_pool.DescriptorPool()
            fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"]))
            for f in fds.file:
                pool.AddSerializedFile(f.SerializeToString())
            cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))
            ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 3, "channelId": channel["id"]}]}))
            got = []
            while len(got) < 3:
                frame = ws.recv(timeout=30)
                if isinstance(frame, str):
                    continue  # later advertisements
                op, sub, log_time = struct.unpack_from("<BIQ", frame)
                assert (op, sub) == (1, 3)
                msg = to_dict(cls.FromString(frame[13:]))
                assert abs(log_time / 1e9 - time.time()) < 60
                assert set(msg["q"]) == {"SR", "SP", "EP", "WY"}
                assert all(np.isfinite(v) for v in msg["q"].values())
                got.append(msg["t"])
            assert got == sorted(got) and got[-1] > got[0]
    finally:
        proc.kill()
        proc.wait()
