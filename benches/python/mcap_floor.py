"""The floor of MCAP recording per control step (issue 15: ≤ 200 bytes and ≤ 1.5 µs of process
CPU per step at 1 kHz, every channel, ``/tf`` at 100 Hz): how small and how cheap any
Foxglove-readable recording of exo's per-step values could be, even in the most favourable
layout, next to what exo's recorder writes today.

Two 1 kHz runs of the RBFNN-DOB on the periodic reference with the paper's disturbance: one
without hardware (the paper's gains, as ``mcap_recording.py``) and one under
``exo.hardware.typical()``. The paper's gains diverge there within 0.1 s at 1 kHz
(``exo.hardware.typical``'s docstring), so that run uses the shipped ``gains="tuned"`` preset
with ``delay_compensation`` = the hardware's actuation delay, the preset made to run under
typical hardware (``tune_under_delay.py``); a control line prints the no-hardware run with that
controller too. The values are every field of ``exo._core.STEP_SCHEMA`` the result holds
(12 without hardware, 15 with: ``q_measured``, ``qd_estimated``, ``tau_commanded``) as float32,
plus ``t`` as float64. Measured:

1. today: the same run recorded by ``exo.McapRecorder`` at float64 and float32 (file size /
   steps, every channel), and the payload bytes of its ``/tf`` messages per step (``mcap``
   reader); the float32 file's ``/tf`` bytes are the "+ /tf" added to the bounds below;
2. bounds, bytes per step: (a) the raw values, 4 B per float32 + 8 B for ``t``, no headers;
   (b) ONE MCAP message per step whose payload is a protobuf with one packed ``repeated float``
   per field (field k, wire type 2, varint length, little-endian f32) and ``t`` as a double
   (field 1), a 31 B message record each, chunks closed every 100 steps (100 ms), each chunk
   compressed with zstd level 1, zstd level 3, lz4 (frame, default) or not at all, with the
   chunk record's own header; counted without / with the (optional) message-index records,
   16 B per message + 15 B per channel and chunk, outside the compressed chunk. (b+) the chunks
   holding also exo's ``/tf``, ``/exo/scene`` and ``/exo/status`` messages of the float32
   file, compressed together: every channel measured, not added. (c) not streamable: every
   value column (one field of one joint, or ``t``) contiguous, all columns one after the other,
   zstd level 19 in one go; (c') the same with the bytes of each column transposed (byte
   shuffle) first. File header, schemas, channels and the summary section are not counted
   (constant per file, or optional); the real-file check below prints what they add;
3. CPU floor: process CPU (``time.process_time``, best of ``--repeats``) of ONLY compressing the
   chunks of layout (b) — the compressor's cost alone, no encoding, no records, no I/O — per
   step. Python's per-call overhead is included; it is measured by compressing a 1-byte buffer
   as many times and printed.

Checks: one step of (b) is decoded back with ``struct`` and compared with the float32-rounded
values; the hand-rolled payload is compared byte for byte with the ``protobuf`` package's
serialisation of the same message (a dynamic ``FloorStep`` message); every compressed chunk is
decompressed and compared; and layout (b) at zstd level 3 is written as a real MCAP file with
the ``mcap`` package's ``Writer`` (a chunk closed every 100 messages, all indexes), read back,
and its chunk and message-index bytes compared with the computed ones.

``zstandard``, ``lz4``, ``mcap`` and ``protobuf`` are needed only for this bench (they are in
the dev venv). Run from the checkout, with the built extension in ``python/exo``:

    PYTHONPATH=$PWD/python python benches/python/mcap_floor.py [--duration 10] [--repeats 5]
"""

from __future__ import annotations

import argparse
import datetime
import gc
import os
import struct
import tempfile
import time
import warnings
import zlib
from collections.abc import Callable
from typing import Any

import exo
import lz4.frame
import numpy as np
import zstandard
from exo import _core
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, IndexType, Writer

#: Steps per chunk (100 ms at 1 kHz, as exo's writer).
CHUNK_STEPS = 100
#: MCAP message record header: opcode 1, length 8, channel id 2, sequence 4, log time 8, publish time 8.
MESSAGE_HEADER = 31
#: MCAP message-index entry (log time, offset) and record header (opcode, length, channel, array length).
INDEX_ENTRY = 16
INDEX_HEADER = 1 + 8 + 2 + 4
#: Log time of step 0, ns (any epoch: only the deltas matter to the compressor).
T0_NS = 1_765_800_000_000_000_000
#: The topics of exo's recording that are not the per-step channels.
OTHER_TOPICS = ("/tf", "/exo/scene", "/exo/status")
STEP_CHANNEL = 1
#: Channel ids of the other topics in layout (b+).
OTHER_CHANNELS = {topic: STEP_CHANNEL + 1 + i for i, topic in enumerate(OTHER_TOPICS)}


def chunk_header(compression: str) -> int:
    """Bytes of a chunk record around its (compressed) records: opcode, length, start and end
    time, uncompressed size, CRC, compression string, records length."""
    return 1 + 8 + 8 + 8 + 8 + 4 + 4 + len(compression) + 8


def varint(n: int) -> bytes:
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def read_varint(buf: bytes, i: int) -> tuple[int, int]:
    n = shift = 0
    while True:
        b = buf[i]
        i += 1
        n |= (b & 0x7F) << shift
        shift += 7
        if not b & 0x80:
            return n, i


# ---------------------------------------------------------------------------------------------
# the runs


def runs(arm: exo.ArmModel) -> dict[str, tuple[Callable[[], Any], Any]]:
    """label → (controller factory, hardware)."""
    hw = exo.hardware.typical()
    delay = exo.hardware.actuation_delay(hw)

    def tuned() -> Any:
        return exo.RbfnnDobController(arm, gains="tuned", delay_compensation=delay)

    return {
        "no hardware": (lambda: exo.RbfnnDobController(arm), None),
        "typical hardware": (tuned, hw),
        "control: no hardware, tuned": (tuned, None),
    }


def simulate(arm: exo.ArmModel, make: Callable[[], Any], hw: Any, args: Any, record: Any = None) -> Any:
    return exo.simulate(
        arm,
        make(),
        exo.trajectory.periodic(),
        duration=args.duration,
        dt=args.dt,
        disturbance="paper",
        hardware=hw,
        record=record,
    )


def step_fields(res: Any) -> list[tuple[str, np.ndarray]]:
    """Every STEP_SCHEMA field the result holds, float32, (steps, n)."""
    out = []
    for name, _unit, _per_joint, _doc in _core.STEP_SCHEMA:
        a = getattr(res, name, None)
        if a is None:
            continue
        a = np.asarray(a, dtype=np.float32)
        out.append((name, a.reshape(len(res.t), -1)))
    return out


def today(arm: exo.ArmModel, make: Callable[[], Any], hw: Any, args: Any, ref: Any, d: str) -> dict[str, Any]:
    """exo's recorder on the same run at float64 and float32: file bytes and the other channels."""
    out: dict[str, Any] = {}
    for precision in ("float64", "float32"):
        path = os.path.join(d, f"today_{precision}.mcap")
        rec = exo.McapRecorder(path, arm.joint_names, precision=precision)
        res = simulate(arm, make, hw, args, record=rec)
        if not rec.closed:
            rec.close()
        for name, a in step_fields(ref):
            assert np.array_equal(np.asarray(getattr(res, name), dtype=np.float32).reshape(a.shape), a), name
        tf_bytes = 0
        other: list[tuple[int, str, bytes]] = []  # (log time relative to the first step, ns; topic; payload)
        start = None
        with open(path, "rb") as f:
            for _schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
                if start is None:
                    start = message.log_time
                if channel.topic == "/tf":
                    tf_bytes += len(message.data)
                if channel.topic in OTHER_TOPICS:
                    other.append((message.log_time - start, channel.topic, bytes(message.data)))
        out[precision] = {"bytes": os.path.getsize(path), "tf": tf_bytes, "other": other}
    return out


# ---------------------------------------------------------------------------------------------
# layout (b): one protobuf message per step


def step_payloads(t: np.ndarray, fields: list[tuple[str, np.ndarray]]) -> np.ndarray:
    """(steps, P) uint8: t as double (field 1), then field k + 2 as a packed repeated float."""
    steps = len(t)
    cols = [np.full((steps, 1), (1 << 3) | 1, np.uint8), t.astype("<f8").view(np.uint8).reshape(steps, 8)]
    for k, (_name, a) in enumerate(fields):
        head = np.frombuffer(varint(((k + 2) << 3) | 2) + varint(4 * a.shape[1]), np.uint8)
        cols.append(np.broadcast_to(head, (steps, len(head))))
        cols.append(np.ascontiguousarray(a, dtype="<f4").view(np.uint8).reshape(steps, -1))
    return np.ascontiguousarray(np.concatenate(cols, axis=1))


def message_records(payloads: np.ndarray, log_ns: np.ndarray, channel: int) -> np.ndarray:
    """(steps, 31 + P) uint8: MCAP message records (opcode 0x05), sequence = step."""
    steps, p = payloads.shape
    dt = np.dtype(
        [
            ("op", "u1"),
            ("len", "<u8"),
            ("ch", "<u2"),
            ("seq", "<u4"),
            ("log", "<u8"),
            ("pub", "<u8"),
            ("data", "u1", (p,)),
        ]
    )
    r = np.zeros(steps, dt)
    r["op"] = 0x05
    r["len"] = 2 + 4 + 8 + 8 + p
    r["ch"] = channel
    r["seq"] = np.arange(steps)
    r["log"] = log_ns
    r["pub"] = log_ns
    r["data"] = payloads
    assert dt.itemsize == MESSAGE_HEADER + p
    return r.view(np.uint8).reshape(steps, -1)


def other_record(log_ns: int, channel: int, seq: int, data: bytes) -> bytes:
    return struct.pack("<BQHIQQ", 0x05, 2 + 4 + 8 + 8 + len(data), channel, seq, log_ns, log_ns) + data


def chunks_of(
    records: np.ndarray, steps_log_ns: np.ndarray, other: list[tuple[int, str, bytes]] | None, dt: float
) -> tuple[list[bytes], list[int]]:
    """The uncompressed records of each 100-step chunk (the other messages after the step of
    their log time), and each chunk's message-index bytes (one index record per channel
    present)."""
    steps = len(records)
    extra: dict[int, list[tuple[int, bytes]]] = {}
    seqs = dict.fromkeys(OTHER_CHANNELS.values(), 0)
    for rel_ns, topic, data in other or ():
        k = min(steps - 1, round(rel_ns * 1e-9 / dt))
        ch = OTHER_CHANNELS[topic]
        extra.setdefault(k, []).append((ch, other_record(int(steps_log_ns[k]), ch, seqs[ch], data)))
        seqs[ch] += 1
    chunks, index = [], []
    for s in range(0, steps, CHUNK_STEPS):
        e = min(steps, s + CHUNK_STEPS)
        if not extra:
            chunks.append(records[s:e].tobytes())
            index.append(INDEX_HEADER + INDEX_ENTRY * (e - s))
            continue
        parts, per_channel = [], {STEP_CHANNEL: e - s}
        for k in range(s, e):
            parts.append(records[k].tobytes())
            for ch, rec in extra.get(k, ()):
                parts.append(rec)
                per_channel[ch] = per_channel.get(ch, 0) + 1
        chunks.append(b"".join(parts))
        index.append(sum(INDEX_HEADER + INDEX_ENTRY * n for n in per_channel.values()))
    return chunks, index


def codecs() -> dict[str, tuple[str, Callable[[bytes], bytes], Callable[[bytes], bytes]]]:
    """label → (MCAP compression string, compress, decompress)."""
    z1, z3 = zstandard.ZstdCompressor(level=1), zstandard.ZstdCompressor(level=3)
    dz = zstandard.ZstdDecompressor()
    return {
        "none": ("", lambda b: b, lambda b: b),
        "lz4": ("lz4", lz4.frame.compress, lz4.frame.decompress),
        "zstd 1": ("zstd", z1.compress, dz.decompress),
        "zstd 3": ("zstd", z3.compress, dz.decompress),
    }


def chunked_bytes(chunks: list[bytes], index: list[int], codec: tuple[str, Any, Any]) -> tuple[int, int]:
    """(bytes without, with message indexes) of the chunks compressed with ``codec``."""
    name, comp, decomp = codec
    total = 0
    for c in chunks:
        z = comp(c)
        assert decomp(z) == c
        total += chunk_header(name) + len(z)
    return total, total + sum(index)


def cpu_us_per_step(fn: Callable[[bytes], Any], chunks: list[bytes], steps: int, repeats: int) -> float:
    best = float("inf")
    gc.disable()
    try:
        for _ in range(repeats):
            t0 = time.process_time()
            for c in chunks:
                fn(c)
            best = min(best, time.process_time() - t0)
    finally:
        gc.enable()
    return best / steps * 1e6


# ---------------------------------------------------------------------------------------------
# checks


def floor_message_class(fields: list[tuple[str, np.ndarray]]) -> Any:
    fd = descriptor_pb2.FileDescriptorProto(
        name=f"exo_floor_{len(fields)}.proto", package="exo_floor", syntax="proto3"
    )
    m = fd.message_type.add(name="FloorStep")
    fdp = descriptor_pb2.FieldDescriptorProto
    m.field.add(name="t", number=1, type=fdp.TYPE_DOUBLE, label=fdp.LABEL_OPTIONAL)
    for k, (name, _a) in enumerate(fields):
        m.field.add(name=name, number=k + 2, type=fdp.TYPE_FLOAT, label=fdp.LABEL_REPEATED)
    pool = descriptor_pool.DescriptorPool()
    pool.Add(fd)
    fds = descriptor_pb2.FileDescriptorSet()
    fds.file.append(fd)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName("exo_floor.FloorStep")), fds


def check_payload(
    payload: bytes, k: int, t: np.ndarray, fields: list[tuple[str, np.ndarray]], cls: Any
) -> None:
    """Decode step ``k`` with struct and with protobuf; compare with the float32 values."""
    i = 0
    key, i = read_varint(payload, i)
    assert key == (1 << 3) | 1
    (tk,) = struct.unpack_from("<d", payload, i)
    i += 8
    assert tk == t[k]
    for n, (name, a) in enumerate(fields):
        key, i = read_varint(payload, i)
        assert key == ((n + 2) << 3) | 2, name
        length, i = read_varint(payload, i)
        vals = struct.unpack_from(f"<{length // 4}f", payload, i)
        i += length
        assert np.array_equal(np.array(vals, np.float32), a[k]), name
    assert i == len(payload)
    msg = cls()
    msg.ParseFromString(payload)
    assert msg.t == t[k]
    for name, a in fields:
        assert np.array_equal(np.array(getattr(msg, name), np.float32), a[k]), name
    if t[k] != 0.0:  # proto3 leaves a zero t out
        assert msg.SerializeToString() == payload


def check_real_file(
    path: str,
    payloads: np.ndarray,
    log_ns: np.ndarray,
    fds: Any,
    cls: Any,
    chunks: list[bytes],
    index: list[int],
) -> tuple[int, int]:
    """Layout (b), zstd 3, written by mcap's Writer; returns (file bytes, chunk + index bytes)."""
    with open(path, "wb") as f:
        w = Writer(f, chunk_size=1 << 40, compression=CompressionType.ZSTD, index_types=IndexType.ALL)
        w.start(profile="", library="exo mcap_floor")
        sid = w.register_schema("exo_floor.FloorStep", "protobuf", fds.SerializeToString())
        cid = w.register_channel("/exo/step", "protobuf", sid)
        assert cid == STEP_CHANNEL, cid  # the same records as the computed chunks
        for k in range(len(payloads)):
            w.add_message(cid, int(log_ns[k]), payloads[k].tobytes(), int(log_ns[k]), sequence=k)
            if (k + 1) % CHUNK_STEPS == 0:
                w.flush()
        w.finish()
    with open(path, "rb") as f:
        r = make_reader(f)
        summary = r.get_summary()
        n = 0
        for _s, _c, m in r.iter_messages():
            if n in (0, len(payloads) // 2):
                msg = cls()
                msg.ParseFromString(m.data)
                assert m.data == payloads[n].tobytes()
            n += 1
        assert n == len(payloads)
    assert len(summary.chunk_indexes) == len(chunks)
    assert sum(ci.message_index_length for ci in summary.chunk_indexes) == sum(index)
    # the Writer's chunks hold the same records (the first one also the schema and channel
    # records), compressed by zstandard.compress (level 3) as the computed chunks
    with open(path, "rb") as f:
        got = [r for r in StreamReader(f, emit_chunks=True).records if isinstance(r, Chunk)]
    assert len(got) == len(chunks)
    for i, (c, mine) in enumerate(zip(got, chunks)):
        data = zstandard.ZstdDecompressor().decompress(c.data, max_output_size=c.uncompressed_size)
        assert data == mine if i else data.endswith(mine), i
        if i:
            assert len(c.data) == len(zstandard.compress(mine)), i
    written = sum(ci.chunk_length + ci.message_index_length for ci in summary.chunk_indexes)
    return os.path.getsize(path), written


# ---------------------------------------------------------------------------------------------


def measure(
    label: str, arm: exo.ArmModel, make: Callable[[], Any], hw: Any, args: Any, d: str
) -> dict[str, Any]:
    res = simulate(arm, make, hw, args)
    if not res.ok:
        print(f"warning: {label}: the run {res.status} at t = {res.diverged_at} s ({res.reason})")
    steps = len(res.t)
    t = np.asarray(res.t, np.float64)
    fields = step_fields(res)
    n_values = sum(a.shape[1] for _n, a in fields)
    out: dict[str, Any] = {"steps": steps, "fields": len(fields), "values": n_values, "status": res.status}
    rec = today(arm, make, hw, args, res, d)
    out["today"] = {p: v["bytes"] / steps for p, v in rec.items()}
    out["tf"] = {p: v["tf"] / steps for p, v in rec.items()}
    other = rec["float32"]["other"]
    out["other_payload"] = sum(len(b) for _t, _topic, b in other) / steps
    tf = out["tf"]["float32"]

    out["raw"] = 4 * n_values + 8
    log_ns = T0_NS + np.round(t * 1e9).astype(np.int64)
    payloads = step_payloads(t, fields)
    out["payload"] = payloads.shape[1]
    cls, fds = floor_message_class(fields)
    for k in sorted({0, 1, steps // 2, steps - 1}):
        check_payload(payloads[k].tobytes(), k, t, fields, cls)
    records = message_records(payloads, log_ns, STEP_CHANNEL)
    chunks, index = chunks_of(records, log_ns, None, args.dt)
    chunks_all, index_all = chunks_of(records, log_ns, other, args.dt)
    assert len(b"".join(chunks_all)) == records.size + sum(MESSAGE_HEADER + len(b) for _t, _tp, b in other)
    out["b"], out["b_all"], out["cpu"], out["cpu_all"] = {}, {}, {}, {}
    for name, codec in codecs().items():
        no, yes = chunked_bytes(chunks, index, codec)
        out["b"][name] = (no / steps, yes / steps)
        no, yes = chunked_bytes(chunks_all, index_all, codec)
        out["b_all"][name] = (no / steps, yes / steps)
        if name != "none":
            out["cpu"][name] = cpu_us_per_step(codec[1], chunks, steps, args.repeats)
            out["cpu_all"][name] = cpu_us_per_step(codec[1], chunks_all, steps, args.repeats)
    one = [b"\0"] * len(chunks)
    out["overhead"] = {
        name: cpu_us_per_step(c[1], one, steps, args.repeats)
        for name, c in codecs().items()
        if name != "none"
    }
    out["crc"] = cpu_us_per_step(zlib.crc32, chunks, steps, args.repeats)
    out["tf_added"] = tf
    size, written = check_real_file(os.path.join(d, "floor.mcap"), payloads, log_ns, fds, cls, chunks, index)
    out["real_file"] = (size / steps, written / steps)

    columns = [t.astype("<f8").tobytes()] + [
        np.ascontiguousarray(a[:, j], dtype="<f4").tobytes() for _n, a in fields for j in range(a.shape[1])
    ]
    z19 = zstandard.ZstdCompressor(level=19)
    out["c"] = len(z19.compress(b"".join(columns))) / steps

    def shuffle(col: bytes, width: int) -> bytes:
        return np.frombuffer(col, np.uint8).reshape(-1, width).T.tobytes()

    shuffled = [shuffle(columns[0], 8)] + [shuffle(c, 4) for c in columns[1:]]
    out["c_shuffled"] = len(z19.compress(b"".join(shuffled))) / steps
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds of each run (default 10)")
    ap.add_argument("--repeats", type=int, default=5, help="timings: best of this many (default 5)")
    ap.add_argument("--dt", type=float, default=1e-3, help=argparse.SUPPRESS)
    args = ap.parse_args()
    # the paper's gains are past the discrete-time limit on EP and WY at 1 ms (known, docs/)
    warnings.filterwarnings("ignore", category=exo.StabilityWarning)
    load0 = os.getloadavg()
    arm = exo.ArmModel()
    results: dict[str, dict[str, Any]] = {}
    with tempfile.TemporaryDirectory() as d:
        for label, (make, hw) in runs(arm).items():
            results[label] = measure(label, arm, make, hw, args, d)
    load1 = os.getloadavg()
    cols = ("no hardware", "typical hardware")
    r = [results[c] for c in cols]

    def f(x: float) -> str:
        return f"{x:.1f}"

    def pair(p: tuple[float, float]) -> str:
        return f"{p[0]:.1f} / {p[1]:.1f}"

    print(
        f"# MCAP floor per control step — {datetime.datetime.now().astimezone():%Y-%m-%d %H:%M %Z}, "
        f"exo {getattr(exo, '__version__', '?')}, load average {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f} "
        f"(start), {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f} (end)"
    )
    print()
    print(f"{args.duration:g} s at dt = {args.dt * 1e3:g} ms; timings best of {args.repeats}.")
    for c, x in zip(cols, r):
        print(
            f"- {c}: {x['steps']} steps ({x['status']}), {x['fields']} fields, {x['values']} float32 values + t per step; "
            f"layout (b) payload {x['payload']} B + {MESSAGE_HEADER} B record; /tf payload {x['tf']['float32']:.1f} B/step "
            f"(float64 file {x['tf']['float64']:.1f}); /tf + /exo/scene + /exo/status payload {x['other_payload']:.1f} B/step"
        )
    print()
    print(
        "B = bytes per step; cells of (b) and (b+): without / with the message-index records. "
        '"+ /tf" adds the measured /tf payload bytes per step of the float32 file (uncompressed); '
        "(b+) puts exo's /tf, /exo/scene and /exo/status messages in the same chunks instead. "
        "µs = process CPU per step of ONLY compressing the 100-step chunks of (b), resp. (b+) "
        "(no encoding, no records, no I/O; best of --repeats; Python's per-call overhead included, "
        "measured in the last rows)."
    )
    print()
    head = " | ".join(f"{c}: B | {c} + /tf: B | {c}: µs" for c in cols)
    print(f"| layout | {head} |")
    print("|---|" + "---:|" * 6)

    def row(what: str, cells: list[str]) -> None:
        print(f"| {what} | " + " | ".join(cells) + " |")

    for p in ("float64", "float32"):
        row(
            f"today: exo.McapRecorder {p}, 6 msgs/step, zstd 1 (file size, every channel)",
            [c for x in r for c in ("—", f"**{f(x['today'][p])}**", "—")],
        )
    row("(a) raw values, no headers", [c for x in r for c in (f(x["raw"]), f(x["raw"] + x["tf_added"]), "—")])
    for name in ("none", "lz4", "zstd 1", "zstd 3"):
        cells = []
        for x in r:
            b = x["b"][name]
            us = "0" if name == "none" else f"{x['cpu'][name]:.3f}"
            cells += [pair(b), pair((b[0] + x["tf_added"], b[1] + x["tf_added"])), us]
        row(f"(b) 1 msg/step, 100-step chunks, {name}", cells)
    for name in ("none", "lz4", "zstd 1", "zstd 3"):
        cells = []
        for x in r:
            us = "0" if name == "none" else f"{x['cpu_all'][name]:.3f}"
            cells += ["—", pair(x["b_all"][name]), us]
        row(f"(b+) as (b) + /tf, scene, status in the chunks, {name}", cells)
    for key, what in (
        ("c", "(c) columns, zstd 19, not streamable"),
        ("c_shuffled", "(c') byte-shuffled columns, zstd 19, not streamable"),
    ):
        row(what, [c for x in r for c in (f(x[key]), f(x[key] + x["tf_added"]), "—")])
    for name in ("lz4", "zstd 1", "zstd 3"):
        row(
            f"Python call overhead: {name} of a 1-byte buffer, as many calls as chunks",
            [c for x in r for c in ("", "", f"{x['overhead'][name]:.3f}")],
        )
    row(
        "(aside) zlib.crc32 of the (b) chunks (MCAP's optional CRC)",
        [c for x in r for c in ("", "", f"{x['crc']:.3f}")],
    )
    print()
    for c, x in zip(cols, r):
        size, written = x["real_file"]
        print(
            f"Check, {c}: (b) at zstd 3 written by mcap.Writer and read back: {size:.1f} B/step for the whole file "
            f"(header, schema, channel, summary included), chunk + message-index records {written:.2f} B/step "
            f"(computed: {x['b']['zstd 3'][1]:.2f}; the first chunk also holds the schema and channel); its "
            f"chunks decompress to the computed records; payloads decode (struct, protobuf) to the float32 values."
        )
    ctl = results["control: no hardware, tuned"]
    print(
        f"Control (the typical-hardware run's controller without hardware, {ctl['fields']} fields): "
        f"(b) zstd 1 {pair(ctl['b']['zstd 1'])}, (c) {ctl['c']:.1f}, today float32 {ctl['today']['float32']:.1f} B/step "
        f"(no hardware, paper gains: {pair(r[0]['b']['zstd 1'])}, {r[0]['c']:.1f}, {r[0]['today']['float32']:.1f})."
    )


if __name__ == "__main__":
    main()
