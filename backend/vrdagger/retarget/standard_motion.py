"""The retargeting error a hand spec gets on the standard motion (`vrdagger hand check` prints it).

The standard motion is `synthetic_hand.scripted_motion`: 3 s at 90 Hz of reaching, closing, wrist rotation and
opening, generated from the embodiment's own reachable configurations, so a perfect retargeter reaches zero
error on any hand; a spec with wrong correspondences, frames or limits does not.
"""

from __future__ import annotations

import numpy as np

from vrdagger.retarget.retargeter import Retargeter
from vrdagger.retarget.synthetic_hand import scripted_motion
from vrdagger.sim.embodiment import EmbodimentSpec

FRAMES = 270  # 3 s at 90 Hz


def standard_motion_errors(spec: EmbodimentSpec | str) -> np.ndarray:
    """Fingertip error (m) per frame of the standard motion."""
    retargeter = Retargeter(spec)
    errors = []
    for sample in scripted_motion(retargeter, FRAMES, seed=0):
        human = sample.joints[:, :3]
        result = retargeter.solve(human, timestamp=sample.time)
        errors.append(retargeter.fingertip_error(result, human))
    return np.asarray(errors)


def standard_motion_summary(spec: EmbodimentSpec | str) -> str:
    errors = standard_motion_errors(spec) * 1000
    return (
        f"fingertips mean {errors.mean():.2f} mm, p95 {np.percentile(errors, 95):.2f} mm, "
        f"max {errors.max():.2f} mm over {len(errors)} frames"
    )
