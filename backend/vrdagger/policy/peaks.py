"""The K highest peaks of an uncertainty trace, at least `min_separation` steps apart (greedy, highest first).

For reporting (`vrdagger score`); snippet selection for review (2 s windows centred on the 3 peaks) lives in
`vrdagger.active`.
"""

from __future__ import annotations

import numpy as np


def top_peaks(trace: np.ndarray, k: int = 3, min_separation: int = 20) -> list[dict]:
    trace = np.asarray(trace, dtype=np.float64)
    chosen: list[int] = []
    for i in np.argsort(-trace, kind="stable"):
        if len(chosen) == k:
            break
        if all(abs(int(i) - j) >= min_separation for j in chosen):
            chosen.append(int(i))
    return [{"step": i, "u": float(trace[i])} for i in chosen]
