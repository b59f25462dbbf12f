"""A synthetic headset: streams hand frames over the session websocket like the WebXR page does.

    summary = asyncio.run(stream("ws://127.0.0.1:8000/ws/sessions/<id>", source="expert", seconds=5))

Sources: ``expert`` (a scripted reach / grasp / rotate motion that starts on the robot hand's pose from the first
POSES frame, so the session starts green) or a file: ``.npz`` with ``joints`` (N, 25, 7) and optional ``tracked``
(N,) and ``rate_hz``, or ``.json`` with the same keys. Frames go out at `rate_hz`: the caller's, else the file's own
``rate_hz``, else 90 Hz like a Quest. A PING
every `ping_every` frames measures the round trip through the live session. The summary has PONG round-trip
percentiles, the STATE frames' alignment / recording counts, the latency the server reports, and the session's
sim time / wall time seen from here (STATE sim times against their arrival times, after `warmup_s`).
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import time
from pathlib import Path

import numpy as np

from vrdagger.protocol import frames

WRIST_BODY_SUFFIX = "right_hand_base"


DEFAULT_RATE_HZ = 90.0  # a Quest's hand-tracking rate


class StreamSourceError(ValueError):
    pass


class ServerLost(ConnectionError):
    """The server refused the session (closed the socket before HELLO) or went away while frames were still to be
    sent; the message says which, with the close code and reason."""


def load_stream_file(path: str | Path) -> tuple[np.ndarray, np.ndarray, float]:
    path = Path(path)
    if not path.is_file():
        raise StreamSourceError(f"{path}: no such file")
    try:
        if path.suffix == ".npz":
            data = dict(np.load(path))
        elif path.suffix == ".json":
            data = json.loads(path.read_text())
        else:
            raise StreamSourceError(f"{path}: expected a .npz or .json stream file")
    except (OSError, ValueError) as exc:
        raise StreamSourceError(f"{path}: cannot read: {exc}") from None
    if "joints" not in data:
        raise StreamSourceError(f"{path}: missing 'joints' (N, 25, 7)")
    joints = np.asarray(data["joints"], dtype=np.float32)
    if joints.ndim != 3 or joints.shape[1:] != (25, 7):
        raise StreamSourceError(f"{path}: 'joints' has shape {joints.shape}, expected (N, 25, 7)")
    tracked = np.asarray(data.get("tracked", np.ones(len(joints), bool)), dtype=bool)
    rate_hz = float(np.asarray(data.get("rate_hz", DEFAULT_RATE_HZ)))
    if not np.isfinite(rate_hz) or rate_hz <= 0:
        raise StreamSourceError(f"{path}: 'rate_hz' must be a positive number, got {rate_hz}")
    return joints, tracked, rate_hz


def _binary(message: str | bytes) -> bytes:
    """A websocket message as a data-plane frame: the server sends only binary frames."""
    if isinstance(message, str):
        raise StreamSourceError(f"expected a binary frame, got a text message: {message[:80]!r}")
    return message


def expert_stream(hello: dict, poses: np.ndarray, n_frames: int, rate_hz: float, seed: int = 0):
    """Scripted motion around the robot hand's current pose (from HELLO + the first POSES frame)."""
    from vrdagger.geometry import lie
    from vrdagger.geometry.rotations import quat_to_mat
    from vrdagger.retarget.retargeter import Retargeter
    from vrdagger.retarget.synthetic_hand import human_keypoints

    embodiment = hello.get("embodiment") or "xhand_right"
    rt = Retargeter(embodiment)
    names = hello["bodies"]
    wrist = next(i for i, n in enumerate(names) if n.endswith(rt.spec.root_body))
    p0, r0 = poses[wrist, :3].astype(float), quat_to_mat(poses[wrist, 3:].astype(float))
    q0 = rt.default_q
    closed = rt.lower + 0.5 * (rt.upper - rt.lower)
    out = []
    for k in range(n_frames):
        t = k / rate_hz
        ramp = min(1.0, t / 1.0)
        close = ramp * (0.5 - 0.5 * np.cos(2 * np.pi * t / 2.4))
        q = q0 + close * (closed - q0)
        trans = p0 + ramp * 0.04 * np.sin(2 * np.pi * t / np.array([3.1, 4.3, 5.7]))
        rot = r0 @ lie.so3_exp(ramp * np.array([0.3 * np.sin(2 * np.pi * t / 3.7), 0.0, 0.2 * np.sin(t)]))
        out.append(human_keypoints(rt, q, rot, trans).astype(np.float32))
    return np.stack(out), np.ones(n_frames, bool)


async def stream(
    url: str,
    source: str = "expert",
    seconds: float = 5.0,
    rate_hz: float | None = None,
    ping_every: int = 9,
    seed: int = 0,
    buttons: int = 0,
    warmup_s: float = 1.0,
    token: str | None = None,
) -> dict:
    """Stream for `seconds`, signed in with the bearer `token` (POST /api/auth/tokens); raises ServerLost when
    the server goes away before the end."""
    import websockets

    recorded = None if source == "expert" else load_stream_file(source)
    if rate_hz is None:
        rate_hz = DEFAULT_RATE_HZ if recorded is None else recorded[2]
    try:
        headers = {"Authorization": f"Bearer {token}"} if token else None
        return await _stream(url, headers, recorded, seconds, rate_hz, ping_every, seed, buttons, warmup_s)
    except websockets.ConnectionClosed as closed:
        raise ServerLost(f"the server closed the connection mid-stream ({_closed_reason(closed)})") from None


async def _send_frames(
    ws,
    receiver: asyncio.Task,
    joints,
    tracked,
    n: int,
    rate_hz: float,
    ping_every: int,
    buttons: int,
    pings: dict[int, float],
) -> int:
    """Send `n` hand frames at `rate_hz` (a PING every `ping_every`): the number of pings sent."""
    head = np.array([0, 0, 1.5, 1, 0, 0, 0], np.float32)
    empty = np.zeros((25, 7), np.float32)
    start, ping_seq = time.perf_counter(), 0
    for k in range(n):
        if receiver.done():  # the server closed the socket: say so rather than fail on the next send
            receiver.result()
            raise ServerLost(
                f"the server closed the connection mid-stream (code {ws.close_code}: {ws.close_reason or 'no reason'})"
            )
        i = k % len(joints)
        frame = frames.HandFrame(
            seq=k,
            time=time.perf_counter(),
            left_tracked=False,
            right_tracked=bool(tracked[i]),
            head_tracked=True,
            buttons=buttons,
            head=head,
            right=joints[i] if tracked[i] else empty,
        )
        await ws.send(frames.encode_hand_frame(frame))
        if ping_every and k % ping_every == 0:
            pings[ping_seq] = time.perf_counter()
            await ws.send(frames.encode_ping(ping_seq, time.perf_counter()))
            ping_seq += 1
        await asyncio.sleep(max(0.0, start + (k + 1) / rate_hz - time.perf_counter()))
    return ping_seq


def _closed_reason(closed) -> str:
    received = closed.rcvd
    if received is None:
        return "no close frame: the server went away"
    return f"code {received.code}" + (f": {received.reason}" if received.reason else "")


async def _stream(
    url: str,
    headers: dict[str, str] | None,
    recorded: tuple[np.ndarray, np.ndarray, float] | None,
    seconds: float,
    rate_hz: float,
    ping_every: int,
    seed: int,
    buttons: int,
    warmup_s: float,
) -> dict:
    import websockets

    async with websockets.connect(url, additional_headers=headers, max_size=2**20, compression=None) as ws:
        try:
            header, hello = frames.decode_server_frame(_binary(await ws.recv()))
        except websockets.ConnectionClosed as closed:
            raise ServerLost(f"the server refused the session ({_closed_reason(closed)})") from None
        if header.type != frames.FrameType.HELLO or not isinstance(hello, dict):
            raise StreamSourceError(f"expected HELLO first, got {header.type.name}")
        poses = None
        while poses is None:
            h, payload = frames.decode_server_frame(_binary(await ws.recv()))
            if h.type == frames.FrameType.POSES and isinstance(payload, np.ndarray):
                poses = payload
        n = max(1, int(seconds * rate_hz))
        if recorded is None:
            joints, tracked = expert_stream(hello, poses, n, rate_hz, seed)
        else:
            joints, tracked, _ = recorded
        rtts: list[float] = []
        latencies: list[float] = []
        stats = {"states": 0, "aligned": 0, "recording": 0, "errors": 0, "poses": 0}
        pings: dict[int, float] = {}
        clock: list[tuple[float, float]] = []  # (arrival wall time, sim time) of STATE frames

        async def receiver() -> None:
            async for message in ws:
                h, payload = frames.decode_server_frame(_binary(message))
                if h.type == frames.FrameType.PONG:
                    rtts.append(time.perf_counter() - pings.pop(h.seq, time.perf_counter()))
                elif h.type == frames.FrameType.STATE and isinstance(payload, frames.StateFrame):
                    clock.append((time.perf_counter(), h.time))
                    stats["states"] += 1
                    stats["aligned"] += bool(payload.flags & frames.StateFlag.ALIGNED)
                    stats["recording"] += bool(payload.flags & frames.StateFlag.RECORDING)
                    if np.isfinite(payload.latency_ms):
                        latencies.append(payload.latency_ms)
                elif h.type == frames.FrameType.POSES:
                    stats["poses"] += 1
                elif h.type == frames.FrameType.ERROR:
                    stats["errors"] += 1

        task = asyncio.create_task(receiver())
        start = time.perf_counter()
        try:
            ping_seq = await _send_frames(ws, task, joints, tracked, n, rate_hz, ping_every, buttons, pings)
            await asyncio.sleep(0.2)
            wall = time.perf_counter() - start
            if task.done():
                task.result()  # a receiver that died re-raises here (ConnectionClosed)
        finally:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError, websockets.ConnectionClosed):
                await task  # retrieved either way: no "Task exception was never retrieved" traceback at exit

    def pct(values, q):
        return float(np.percentile(np.array(values) * 1e3, q)) if values else None

    steady = [(w, t) for w, t in clock if w >= start + warmup_s]
    ratio = None
    if len(steady) >= 2 and steady[-1][0] > steady[0][0]:
        ratio = (steady[-1][1] - steady[0][1]) / (steady[-1][0] - steady[0][0])

    return {
        "frames_sent": n,
        "wall_s": wall,
        "rate_hz": n / wall,
        "pings": ping_seq,
        "pongs": len(rtts),
        "rtt_ms_p50": pct(rtts, 50),
        "rtt_ms_p99": pct(rtts, 99),
        "server_latency_ms_p50": float(np.percentile(latencies, 50)) if latencies else None,
        "server_latency_ms_p99": float(np.percentile(latencies, 99)) if latencies else None,
        "sim_over_wall": ratio,
        **stats,
    }
