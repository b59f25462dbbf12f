"""Forward kinematics and site Jacobians of a hand in its wrist (root body) frame, from MuJoCo.

The embodiment's MJCF is compiled alone (no floating base: the root body is fixed at the origin, so its
frame *is* the robot wrist frame in which Eq. 1 writes K^R(q) and v^R(q)). One evaluation is

    qpos <- expand(q);  mj_kinematics;  mj_comPos;  mj_jacSite for each keypoint site

so positions and Jacobians are MuJoCo's own (exact, analytic: for a hinge j that is an ancestor of site s,
d x_s / d q_j = a_j x (x_s - c_j) with world axis a_j and anchor c_j; for a slide, a_j).

Joints coupled to an actuated joint by a linear joint equality (``q_dep = c0 + c1 q_src``, the gripper's
mirrored jaw) are expanded as qpos_e = C q + c, and the chain rule gives J_q = J_dof C. Other unactuated joints
stay at their reference position qpos0.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from vrdagger.sim.embodiment import EmbodimentSpec

_HINGE = int(mujoco.mjtJoint.mjJNT_HINGE)
_SLIDE = int(mujoco.mjtJoint.mjJNT_SLIDE)


class KinematicsError(ValueError):
    """A hand model this kinematics cannot express (a ball joint, a nonlinear coupling, ...)."""


@dataclass
class KinematicsResult:
    """Site positions (S, 3) and, if asked, Jacobians (S, 3, n) w.r.t. the actuated joints, wrist frame."""

    sites: np.ndarray
    jac: np.ndarray | None


class HandKinematics:
    """`evaluate(q)` -> keypoint-site positions and Jacobians in the wrist frame, for actuated joints q (n,)."""

    def __init__(self, model: mujoco.MjModel, root_body: str, joints: list[str], sites: list[str]):
        self.model = model
        self.data = mujoco.MjData(model)
        self.joint_names, self.site_names = list(joints), list(sites)
        self.n = len(joints)
        actuated = [model.joint(j).id for j in joints]
        for j in range(model.njnt):
            if int(model.jnt_type[j]) not in (_HINGE, _SLIDE):
                raise KinematicsError(f"joint {model.joint(j).name!r}: only hinge and slide joints are supported")
        # qpos (= dof for hinge/slide) expansion: qpos = C q + c
        coupling = np.zeros((model.nq, self.n))
        offset = model.qpos0.copy()
        for col, j in enumerate(actuated):
            coupling[model.jnt_qposadr[j], col] = 1.0
            offset[model.jnt_qposadr[j]] = 0.0
        for e in range(model.neq):
            if int(model.eq_type[e]) != int(mujoco.mjtEq.mjEQ_JOINT):
                continue
            dep, src = int(model.eq_obj1id[e]), int(model.eq_obj2id[e])
            if dep in actuated:
                continue
            c = model.eq_data[e][:5]
            if np.any(np.abs(c[2:]) > 1e-12):
                raise KinematicsError(f"joint {model.joint(dep).name!r}: only linear joint couplings are supported")
            adr = model.jnt_qposadr[dep]
            offset[adr] = c[0]
            if src >= 0 and src in actuated:
                coupling[adr, actuated.index(src)] = c[1]
        self.coupling, self.offset = coupling, offset
        self._direct = bool(
            np.allclose(offset, 0) and coupling.shape[0] == self.n and np.array_equal(coupling, np.eye(self.n))
        )
        self._qadr = np.array([model.jnt_qposadr[j] for j in actuated])
        self._identity_dofs = bool(model.nv == self.n and np.array_equal(self._qadr, np.arange(self.n)))
        self.site_ids = [model.site(s).id for s in sites]
        self._site_index = np.array(self.site_ids)
        self._jac_buffers = [np.zeros((len(sites), 3, model.nv)) for _ in range(2)]
        self._flip = 0
        # the root body's (constant) world pose: results are expressed in its frame
        mujoco.mj_kinematics(model, self.data)
        root = model.body(root_body).id
        self._root_pos = self.data.xpos[root].copy()
        self._root_rot = self.data.xmat[root].reshape(3, 3).copy()
        self._root_identity = bool(np.allclose(self._root_pos, 0) and np.allclose(self._root_rot, np.eye(3)))
        self.lower = model.jnt_range[actuated, 0].copy()
        self.upper = model.jnt_range[actuated, 1].copy()
        # buffers of the allocation-free path (`forward` / `jacobians`)
        self._sites_world = np.zeros((len(sites), 3))
        self._sites_local = np.zeros((len(sites), 3))
        self._jac_dof = np.zeros((len(sites), 3, model.nv))
        self._jac_dof_rows = list(zip(self._jac_dof, (int(s) for s in self.site_ids), strict=True))  # views, once
        self._jac_q = np.zeros((len(sites), 3, self.n))
        self._jac_rot = np.zeros((len(sites), 3, self.n))
        self._qpos = np.zeros(model.nq)

    @classmethod
    def from_embodiment(cls, spec: EmbodimentSpec, sites: list[str]) -> HandKinematics:
        return cls(spec.load_mjspec().compile(), spec.root_body, list(spec.joint_names), sites)

    # ---- allocation-free path (the solver's inner loop) ------------------------------------------------------
    def forward(self, q: np.ndarray) -> np.ndarray:
        """qpos <- expand(q); mj_kinematics. Returns the keypoint positions (S, 3) in the wrist frame, in a buffer
        that the next call overwrites."""
        m, d = self.model, self.data
        if self._identity_dofs:
            d.qpos[:] = q
        elif self._direct:
            d.qpos[self._qadr] = q
        else:
            np.matmul(self.coupling, q, out=self._qpos)
            self._qpos += self.offset
            d.qpos[:] = self._qpos
        mujoco.mj_kinematics(m, d)
        d.site_xpos.take(self._site_index, axis=0, out=self._sites_world)
        if self._root_identity:
            return self._sites_world
        np.subtract(self._sites_world, self._root_pos, out=self._sites_world)
        return np.matmul(self._sites_world, self._root_rot, out=self._sites_local)

    def jacobians(self) -> np.ndarray:
        """d sites / d q (S, 3, n), wrist frame, at the configuration of the last `forward` (mj_comPos,
        mj_jacSite); a buffer that the next call overwrites."""
        m, d = self.model, self.data
        mujoco.mj_comPos(m, d)
        jac = self._jac_dof
        for rows, site in self._jac_dof_rows:
            mujoco.mj_jacSite(m, d, rows, None, site)
        if self._identity_dofs:
            out = jac
        elif self._direct:
            out = jac.take(self._qadr, axis=2, out=self._jac_q)
        else:
            out = np.matmul(jac, self.coupling, out=self._jac_q)
        if self._root_identity:
            return out
        return np.matmul(self._root_rot.T, out, out=self._jac_rot)

    def evaluate(self, q: np.ndarray, jacobian: bool = True) -> KinematicsResult:
        m, d = self.model, self.data
        if self._direct:
            d.qpos[self._qadr] = q
        else:
            d.qpos[:] = self.coupling @ q + self.offset
        mujoco.mj_kinematics(m, d)
        sites = d.site_xpos[self._site_index]
        if not self._root_identity:
            sites = (sites - self._root_pos) @ self._root_rot
        if not jacobian:
            return KinematicsResult(sites, None)
        mujoco.mj_comPos(m, d)
        # two alternating buffers: a result stays valid while the next candidate is evaluated
        self._flip ^= 1
        jac = self._jac_buffers[self._flip]
        for i, s in enumerate(self.site_ids):
            mujoco.mj_jacSite(m, d, jac[i], None, s)
        # hinge/slide: dof order = qpos order, so the chain rule through the expansion is J C
        if self._direct:
            out = jac if self._identity_dofs else jac[:, :, self._qadr]
        else:
            out = jac @ self.coupling
        if not self._root_identity:
            out = np.einsum("ji,sjk->sik", self._root_rot, out)
        return KinematicsResult(sites, out)
