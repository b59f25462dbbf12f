"""The demo tabletop (scene id `tabletop`): a table, a four-finger hand on a mocap-welded wrist, and a free cube.

It poses no task and needs no embodiment spec: it is the scene the browser opens by default and the one the data
plane (sessions, streaming, GLB export) is tested end to end with, because it moves on its own
(`DemoTabletopMotion`). The real embodiments and tasks live in `vrdagger.sim.embodiment` and `vrdagger.sim.tasks`.
"""

from __future__ import annotations

import mujoco
import numpy as np


def _finger(name: str, x: float, length: float) -> str:
    """One of the three long fingers: a capsule along +y from the palm's edge at `x`, flexing about x."""
    return f"""      <body name="{name}" pos="{x:g} 0.05 0">
        <joint name="{name}_flex" axis="1 0 0" range="-1.5 0"/>
        <geom class="finger" fromto="0 0 0 0 {length:g} 0"/>
      </body>"""


_FINGERS = "\n".join(_finger(*f) for f in (("index", 0.03, 0.07), ("middle", 0, 0.075), ("ring", -0.03, 0.065)))

DEMO_TABLETOP_XML = f"""
<mujoco model="tabletop">
  <option timestep="0.002" gravity="0 0 -9.81"/>
  <visual><global offwidth="256" offheight="256"/></visual>
  <default>
    <geom friction="1 0.01 0.001" condim="4"/>
    <default class="finger"><geom type="capsule" size="0.009" rgba="0.85 0.7 0.6 1"/></default>
  </default>
  <worldbody>
    <light pos="0 0 2" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="2 2 0.05" rgba="0.35 0.37 0.4 1"/>
    <body name="table" pos="0 0 0.375">
      <geom name="table_top" type="box" size="0.5 0.35 0.025" pos="0 0 0.35" rgba="0.55 0.4 0.25 1"/>
      <geom type="box" size="0.025 0.025 0.35" pos="0.45 0.3 0" rgba="0.45 0.32 0.2 1"/>
      <geom type="box" size="0.025 0.025 0.35" pos="-0.45 0.3 0" rgba="0.45 0.32 0.2 1"/>
      <geom type="box" size="0.025 0.025 0.35" pos="0.45 -0.3 0" rgba="0.45 0.32 0.2 1"/>
      <geom type="box" size="0.025 0.025 0.35" pos="-0.45 -0.3 0" rgba="0.45 0.32 0.2 1"/>
    </body>
    <body name="wrist_target" mocap="true" pos="0 0 1.05"/>
    <body name="hand" pos="0 0 1.05">
      <freejoint name="hand_root"/>
      <geom name="palm" type="box" size="0.045 0.05 0.012" rgba="0.85 0.7 0.6 1" mass="0.3"/>
      <body name="thumb" pos="0.05 -0.03 0" euler="0 0 -0.6">
        <joint name="thumb_flex" axis="0 1 0" range="0 1.5"/>
        <geom class="finger" fromto="0 0 0 0.05 0 0"/>
      </body>
{_FINGERS}
    </body>
    <body name="cube" pos="0.1 0.05 0.8">
      <freejoint name="cube_root"/>
      <geom name="cube_geom" type="box" size="0.03 0.03 0.03" rgba="0.2 0.5 0.9 1" mass="0.1"/>
    </body>
  </worldbody>
  <equality>
    <weld body1="wrist_target" body2="hand" solref="0.02 1"/>
  </equality>
  <actuator>
    <position name="thumb" joint="thumb_flex" kp="2" ctrlrange="0 1.5"/>
    <position name="index" joint="index_flex" kp="2" ctrlrange="-1.5 0"/>
    <position name="middle" joint="middle_flex" kp="2" ctrlrange="-1.5 0"/>
    <position name="ring" joint="ring_flex" kp="2" ctrlrange="-1.5 0"/>
  </actuator>
</mujoco>
"""


def build_demo_tabletop() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(DEMO_TABLETOP_XML)


class DemoTabletopMotion:
    """A scripted wrist and finger motion so that the demo's stream visibly moves: the hand circles above the
    table and opens and closes, period 4 s."""

    period = 4.0

    def __init__(self, model: mujoco.MjModel):
        self.mocap_id = model.body("wrist_target").mocapid[0]
        self.home = np.array([0.0, 0.0, 1.05])

    def apply(self, data: mujoco.MjData) -> None:
        phase = 2 * np.pi * data.time / self.period
        data.mocap_pos[self.mocap_id] = self.home + np.array([0.15 * np.cos(phase), 0.1 * np.sin(phase), 0.0])
        closure = 0.5 * (1 - np.cos(phase))
        data.ctrl[:] = closure * np.array([1.2, -1.2, -1.2, -1.2])
