"""A synthetic headset: streams hand frames over the session websocket like the WebXR page does.

    summary = asyncio.run(stream("ws://127.0.0.1:8000/ws/sessions/<id>", source="expert", seconds=5))

Sources: ``expert`` (a scripted reach / grasp / rotate motion that starts on the robot hand's pose from the first
POSES frame, so the session starts green) or a file: ``.npz`` with ``joints`` (N, 25, 7) and optional ``tracked``
(N,) and ``rate_hz``, or ``.json`` with the same keys. Frames go out at `rate_hz`: the caller's, else the file's own
``rate_hz``, else 90 Hz like a Quest. A PING
every `ping_every` frames measures the round trip through the live session. The summary has PONG round-trip
percentiles, the STATE frames' alignment / recording counts, the latency the server reports, and the session's
sim time / wall time seen from here (STATE sim times against their arrival times); both after `warmup_s`. With
`window_s`, the summary also has them per window of that many seconds (`windows`), for runs that watch drift.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from vrdagger.live.next_episode import NextEpisode, sim_seconds
from vrdagger.protocol import frames
from vrdagger.sim.default_embodiment import DEFAULT_EMBODIMENT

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


class ExpertMotion:
    """Scripted motion around the robot hand's current pose (from HELLO + the first POSES frame): reach, close
    and open the hand, turn the wrist. Frames are made one at a time as they are sent (~0.2 ms each), so a long
    stream holds no minutes of frames in memory and a client with many sessions never stalls its event loop."""

    def __init__(self, hello: dict, poses: np.ndarray, rate_hz: float) -> None:
        from vrdagger.geometry.rotations import quat_to_mat
        from vrdagger.retarget.retargeter import Retargeter

        self.rt = Retargeter(hello.get("embodiment") or DEFAULT_EMBODIMENT)
        names = hello["bodies"]
        wrist = next(i for i, n in enumerate(names) if n.endswith(self.rt.spec.root_body))
        self.p0, self.r0 = poses[wrist, :3].astype(float), quat_to_mat(poses[wrist, 3:].astype(float))
        self.q0 = self.rt.default_q
        self.closed = self.rt.lower + 0.5 * (self.rt.upper - self.rt.lower)
        self.rate_hz = rate_hz

    def frame(self, k: int) -> np.ndarray:
        from vrdagger.geometry import lie
        from vrdagger.retarget.synthetic_hand import human_keypoints

        t = k / self.rate_hz
        ramp = min(1.0, t / 1.0)
        close = ramp * (0.5 - 0.5 * np.cos(2 * np.pi * t / 2.4))
        q = self.q0 + close * (self.closed - self.q0)
        trans = self.p0 + ramp * 0.04 * np.sin(2 * np.pi * t / np.array([3.1, 4.3, 5.7]))
        rot = self.r0 @ lie.so3_exp(ramp * np.array([0.3 * np.sin(2 * np.pi * t / 3.7), 0.0, 0.2 * np.sin(t)]))
        return human_keypoints(self.rt, q, rot, trans).astype(np.float32)


def expert_stream(hello: dict, poses: np.ndarray, n_frames: int, rate_hz: float, seed: int = 0):
    """The first `n_frames` of the expert motion at once: ((n, 25, 7) joints, (n,) tracked)."""
    motion = ExpertMotion(hello, poses, rate_hz)
    return np.stack([motion.frame(k) for k in range(n_frames)]), np.ones(n_frames, bool)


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
    window_s: float | None = None,
) -> dict:
    """Stream for `seconds`, signed in with the bearer `token` (POST /api/auth/tokens); raises ServerLost when
    the server goes away before the end."""
    import websockets

    recorded = None if source == "expert" else load_stream_file(source)
    if rate_hz is None:
        rate_hz = DEFAULT_RATE_HZ if recorded is None else recorded[2]
    try:
        headers = {"Authorization": f"Bearer {token}"} if token else None
        summary, arrivals = await _stream(url, headers, recorded, seconds, rate_hz, ping_every, seed, buttons, warmup_s)
    except websockets.ConnectionClosed as closed:
        raise ServerLost(f"the server closed the connection mid-stream ({_closed_reason(closed)})") from None
    if window_s:
        summary["windows"] = _windows(arrivals, window_s)
    return summary


def _windows(arrivals: list[tuple[float, float, float]], window_s: float) -> list[dict]:
    """(arrival s since start, sim time, latency ms) of steady STATE frames -> per window: latency p50 / p99 and
    sim time / wall time."""
    out = []
    if not arrivals:
        return out
    data = np.array(arrivals)
    for start in np.arange(data[0, 0], data[-1, 0], window_s):
        rows = data[(data[:, 0] >= start) & (data[:, 0] < start + window_s)]
        if len(rows) < 2:
            continue
        latency = rows[np.isfinite(rows[:, 2]), 2]
        out.append(
            {
                "t_s": float(start),
                "latency_ms_p50": float(np.percentile(latency, 50)) if len(latency) else None,
                "latency_ms_p99": float(np.percentile(latency, 99)) if len(latency) else None,
                "sim_over_wall": sim_seconds(rows[:, 1]) / float(rows[-1, 0] - rows[0, 0]),
            }
        )
    return out


async def _send_frames(
    ws,
    receiver: asyncio.Task,
    source: Callable[[int], tuple[np.ndarray, bool]],
    n: int,
    rate_hz: float,
    ping_every: int,
    buttons: int,
    pings: dict[int, float],
    next_episode: NextEpisode | None = None,
) -> int:
    """Send `n` hand frames at `rate_hz`, frame k's joints and tracked flag from `source(k)` (a PING every
    `ping_every`): the number of pings sent."""
    head = np.array([0, 0, 1.5, 1, 0, 0, 0], np.float32)
    empty = np.zeros((25, 7), np.float32)
    start, ping_seq = time.perf_counter(), 0
    for k in range(n):
        if receiver.done():  # the server closed the socket: say so rather than fail on the next send
            receiver.result()
            raise ServerLost(
                f"the server closed the connection mid-stream (code {ws.close_code}: {ws.close_reason or 'no reason'})"
            )
        joints, tracked = source(k)
        frame = frames.HandFrame(
            seq=k,
            time=time.perf_counter(),
            left_tracked=False,
            right_tracked=tracked,
            head_tracked=True,
            buttons=buttons,
            head=head,
            right=joints if tracked else empty,
        )
        await ws.send(frames.encode_hand_frame(frame))
        for control in next_episode.frames_due(k, time.perf_counter()) if next_episode else ():
            await ws.send(control)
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
) -> tuple[dict, list[tuple[float, float, float]]]:
    """The summary and the steady STATE frames' (arrival s since start, sim time, latency ms)."""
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
        if recorded is None:  # its retargeter is built off the event loop: other sessions keep streaming
            motion = await asyncio.to_thread(ExpertMotion, hello, poses, rate_hz)

            def source(k: int) -> tuple[np.ndarray, bool]:
                return motion.frame(k), True
        else:
            joints, tracked, _ = recorded

            def source(k: int) -> tuple[np.ndarray, bool]:
                return joints[k % len(joints)], bool(tracked[k % len(joints)])

        rtts: list[float] = []
        stats = {"states": 0, "aligned": 0, "recording": 0, "errors": 0, "poses": 0}
        errors: list[str] = []  # the ERROR frames' "code: message", in order
        pings: dict[int, float] = {}
        clock: list[tuple[float, float, float]] = []  # (arrival wall time, sim time, latency ms) of STATE frames

        async def receiver() -> None:
            async for message in ws:
                h, payload = frames.decode_server_frame(_binary(message))
                if h.type == frames.FrameType.PONG:
                    rtts.append(time.perf_counter() - pings.pop(h.seq, time.perf_counter()))
                elif h.type == frames.FrameType.STATE and isinstance(payload, frames.StateFrame):
                    clock.append((time.perf_counter(), h.time, payload.latency_ms))
                    stats["states"] += 1
                    stats["aligned"] += bool(payload.flags & frames.StateFlag.ALIGNED)
                    stats["recording"] += bool(payload.flags & frames.StateFlag.RECORDING)
                    next_episode.saw_state(payload.flags)
                elif h.type == frames.FrameType.POSES:
                    stats["poses"] += 1
                elif h.type == frames.FrameType.ERROR and isinstance(payload, frames.ErrorBody):
                    stats["errors"] += 1
                    errors.append(f"{payload.code}: {payload.message}")

        next_episode = NextEpisode(seed, record=bool(buttons & frames.Button.RECORD))
        task = asyncio.create_task(receiver())
        start = time.perf_counter()
        try:
            ping_seq = await _send_frames(ws, task, source, n, rate_hz, ping_every, buttons, pings, next_episode)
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

    steady = [(w, t) for w, t, _ in clock if w >= start + warmup_s]
    # the server's hand-frame age at state send, in steady state (not the first frames' start-up)
    latencies = [ms for w, _, ms in clock if w >= start + warmup_s and np.isfinite(ms)]
    ratio = None
    if len(steady) >= 2 and steady[-1][0] > steady[0][0]:
        ratio = sim_seconds(np.array([t for _, t in steady])) / (steady[-1][0] - steady[0][0])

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
        "episodes_started": 1 + next_episode.started,
        **stats,
        "error_messages": errors,
    }, [(w - start, t, ms) for w, t, ms in clock if w >= start + warmup_s]
