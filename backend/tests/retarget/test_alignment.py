"""The alignment monitor's gate: green at or below tau, red -> green only at tau - hysteresis."""

from __future__ import annotations

import numpy as np

from vrdagger.retarget.alignment import AlignmentMonitor


def test_hysteresis_gates_red_to_green_and_matches_says_so_without_changing_state():
    monitor = AlignmentMonitor(tau=0.15, hysteresis=0.05)
    robot = np.zeros((4, 3))
    at = lambda d: robot + np.array([d, 0.0, 0.0])  # noqa: E731 - every keypoint d metres off
    assert not monitor.matches(at(0.12), robot)  # within tau but not tau - h: red stays red
    assert not monitor.update(at(0.12), robot).ok
    assert monitor.matches(at(0.09), robot) and not monitor.ok  # matches() leaves the state alone
    assert monitor.update(at(0.09), robot).changed
    assert monitor.update(at(0.14), robot).ok  # green stays green up to tau
    assert not monitor.update(None, robot).ok  # lost tracking is red
