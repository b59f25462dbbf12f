"""What a live stream counts and times, and its `stats()` summary.

Per control step (`tick_seconds`: retarget -> step -> encode) and per applied hand frame (`frame_seconds`: its
decode plus the step that applied it), in wall time and in the thread's CPU time (`frame_cpu_seconds`: what the
work costs, without the time others held the cores). Bounded: the newest 4096 of each.
"""

from __future__ import annotations

import time
from collections import Counter, deque

import numpy as np

FRAME_QUANTILES = (1, 5, 10, 25, 50, 75, 90, 95, 98, 99, 99.5, 99.9, 100)  # per-frame time distribution in stats()
WINDOW = 4096


class LiveMetrics:
    def __init__(self) -> None:
        self.ticks = 0
        self.hand_frames = 0
        self.coalesced = 0  # hand frames replaced by a newer one before a tick applied them
        self.errors: Counter[int] = Counter()  # ERROR frames sent, by code
        self.episodes_finished = 0
        self.tick_seconds: deque[float] = deque(maxlen=WINDOW)
        self.frame_seconds: deque[float] = deque(maxlen=WINDOW)
        self.frame_cpu_seconds: deque[float] = deque(maxlen=WINDOW)
        self.latest_decode_s = 0.0  # the newest hand frame's decode, added to the step that applies it
        self.latest_decode_cpu_s = 0.0

    def decoded(self, wall_s: float, cpu_s: float) -> None:
        """A hand frame arrived (decoded in `wall_s` / `cpu_s`)."""
        self.hand_frames += 1
        self.latest_decode_s = wall_s
        self.latest_decode_cpu_s = cpu_s

    def tick_done(self, start: float, cpu_start: float, applied_new_frame: bool) -> None:
        """A control step that began at `start` (perf_counter) / `cpu_start` (thread_time) has its frames encoded."""
        elapsed = time.perf_counter() - start
        self.tick_seconds.append(elapsed)
        if applied_new_frame:
            self.frame_seconds.append(elapsed + self.latest_decode_s)
            self.frame_cpu_seconds.append(time.thread_time() - cpu_start + self.latest_decode_cpu_s)

    def stats(
        self, sim_time: float, recorded_steps: int = 0, recorded_while_red: int = 0, record_failures: int = 0
    ) -> dict:
        """Counters and timing percentiles (ms): `tick_ms` per control step, `frame_ms` per applied hand frame;
        the recording's counters come from its owner (`EpisodeRecording`)."""
        ticks = np.array(self.tick_seconds) * 1e3
        per_frame = np.array(self.frame_seconds) * 1e3
        per_frame_cpu = np.array(self.frame_cpu_seconds) * 1e3

        def pct(a: np.ndarray, q: float) -> float | None:
            return float(np.percentile(a, q)) if len(a) else None

        return {
            "ticks": self.ticks,
            "hand_frames": self.hand_frames,
            "coalesced": self.coalesced,
            "errors": {str(k): v for k, v in self.errors.items()},
            "sim_time": sim_time,
            "tick_ms_p50": pct(ticks, 50),
            "tick_ms_p99": pct(ticks, 99),
            "frame_ms_p50": pct(per_frame, 50),
            "frame_ms_p99": pct(per_frame, 99),
            "frame_ms_max": float(per_frame.max()) if len(per_frame) else None,
            "frames_applied": len(per_frame),
            "frame_cpu_ms_p50": pct(per_frame_cpu, 50),
            "frame_cpu_ms_p99": pct(per_frame_cpu, 99),
            "frame_ms_quantiles": {str(q): pct(per_frame, q) for q in FRAME_QUANTILES},
            "recorded_steps": recorded_steps,
            "recorded_while_red": recorded_while_red,
            "record_failures": record_failures,
            "episodes_finished": self.episodes_finished,
        }
