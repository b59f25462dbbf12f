"""Exact simulation state: everything `mj_step` reads, so restore + same actions = same trajectory, bit for bit.

`SimState` wraps MuJoCo's mjSTATE_INTEGRATION vector (time, qpos, qvel, act, actuator history, qacc_warmstart,
ctrl, applied forces, eq_active, mocap poses, userdata, plugin state, plasticity) with named views. Because the
tasks keep their per-episode parameters and the success latches in userdata, this is also the episode's whole
state. The vector is the same one `mujoco.batch` stores per simulation, so states move freely between a single
environment and a batch.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION
COMPONENTS: tuple[tuple[str, mujoco.mjtState], ...] = tuple(
    (name.removeprefix("mjSTATE_").lower(), value)
    for name, value in mujoco.mjtState.__members__.items()
    if name not in ("mjNSTATE", "mjSTATE_PHYSICS", "mjSTATE_FULLPHYSICS", "mjSTATE_USER", "mjSTATE_INTEGRATION")
)


class StateError(ValueError):
    """A state that does not fit the environment it is restored into."""


def state_size(model: mujoco.MjModel) -> int:
    return int(mujoco.mj_stateSize(model, STATE_SPEC))


@dataclass(frozen=True)
class SimState:
    """One simulation's exact state. `vector` is mjSTATE_INTEGRATION; `signature` names the model it fits."""

    vector: np.ndarray
    signature: str

    @classmethod
    def capture(cls, model: mujoco.MjModel, data: mujoco.MjData, signature: str) -> SimState:
        vec = np.empty(state_size(model))
        mujoco.mj_getState(model, data, vec, STATE_SPEC)
        return cls(vec, signature)

    def restore(self, model: mujoco.MjModel, data: mujoco.MjData, signature: str) -> None:
        """Write the state into `data` and recompute derived quantities (mj_forward)."""
        if signature != self.signature:
            raise StateError(f"state was captured in {self.signature!r}, cannot restore into {signature!r}")
        if self.vector.shape != (state_size(model),):
            raise StateError(f"state has {self.vector.size} numbers, the model needs {state_size(model)}")
        if not np.all(np.isfinite(self.vector)):
            raise StateError("state contains NaN or inf")
        vec = np.ascontiguousarray(self.vector, dtype=np.float64)
        mujoco.mj_setState(model, data, vec, STATE_SPEC)
        # mj_forward recomputes positions, sensors and contacts from the restored state, but its constraint
        # solve also overwrites qacc_warmstart (the solver's initial guess for the next step): set the state
        # again so that the next mj_step starts from exactly the recorded guess.
        mujoco.mj_forward(model, data)
        mujoco.mj_setState(model, data, vec, STATE_SPEC)

    def fields(self, model: mujoco.MjModel) -> dict[str, np.ndarray]:
        """Named views: time, qpos, qvel, act, history, warmstart, ctrl, qfrc_applied, ..., userdata."""
        out, i = {}, 0
        for name, bit in COMPONENTS:
            n = int(mujoco.mj_stateSize(model, bit))
            out[name] = self.vector[i : i + n]
            i += n
        return out

    def to_dict(self) -> dict:
        return {"signature": self.signature, "vector": self.vector.tolist()}

    @classmethod
    def from_dict(cls, raw: dict) -> SimState:
        try:
            return cls(np.asarray(raw["vector"], dtype=np.float64), str(raw["signature"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise StateError(f"not a serialised SimState: {exc}") from exc

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, SimState)
            and self.signature == other.signature
            and np.array_equal(self.vector, other.vector)
        )

    def __hash__(self) -> int:
        return hash((self.signature, self.vector.tobytes()))
