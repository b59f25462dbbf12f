import { useEffect, useRef, useState } from 'react';
import { useStore } from 'zustand';
import { Quaternion, Vector3 } from 'three';
import { activeSocket } from '../net/link';
import { encodeHandFrame, HAND_FLOATS, InputKind } from '../protocol/frames';
import { connectionStore } from '../state/connectionStore';
import { latestPose } from '../state/poseStore';
import { teleopStore } from '../state/teleopStore';
import { syntheticHandJoints, type WristPose } from './syntheticHand';

export const WRIST_BODY = 'hand/right_hand_base';
const SPEED = 0.15; // m/s
const TURN = 1.0; // rad/s
const HEAD = [-0.65, 0, 1.6, 1, 0, 0, 0];

/** Keys held -> wrist velocity in the MuJoCo world (x away from the operator, y left, z up). */
const MOVES: Record<string, [number, number, number]> = {
  w: [1, 0, 0], s: [-1, 0, 0], a: [0, 1, 0], d: [0, -1, 0], e: [0, 0, 1], q: [0, 0, -1],
};

/**
 * Desktop mode's operator: a synthetic hand that starts on the robot hand and moves with the keyboard
 * (W/S forward/back, A/D left/right, E/Q up/down, J/L roll, I/K pitch, space grip, mouse wheel over the
 * panel: grip), streamed as HAND_FRAMEs at 30 Hz through the same path a headset uses.
 */
export function DesktopDriver() {
  const [enabled, setEnabled] = useState(false);
  const state = useRef({ wrist: null as WristPose | null, grip: 0, keys: new Set<string>(), seq: 0 });
  // a new session (a review's takeover) puts the hand on its robot hand again
  const sessionId = useStore(connectionStore, (c) => c.sessionId);

  useEffect(() => {
    if (!enabled) return;
    const s = state.current;
    const down = (e: KeyboardEvent) => {
      if (e.target instanceof HTMLInputElement) return;
      s.keys.add(e.key.toLowerCase());
      if (e.key === ' ') e.preventDefault();
    };
    const up = (e: KeyboardEvent) => s.keys.delete(e.key.toLowerCase());
    window.addEventListener('keydown', down);
    window.addEventListener('keyup', up);
    const right = new Float32Array(HAND_FLOATS);
    const left = new Float32Array(HAND_FLOATS);
    let last = performance.now();
    const timer = setInterval(() => {
      const now = performance.now();
      const dt = Math.min(0.1, (now - last) / 1000);
      last = now;
      if (!s.wrist) {
        // only the live session's own poses: before its first STATE the scene may still show a replayed clip
        if (teleopStore.getState().states === 0) return;
        const pose = latestPose(WRIST_BODY);
        if (!pose) return;
        s.wrist = { position: new Vector3(pose[0], pose[1], pose[2]), rotation: new Quaternion(pose[4], pose[5], pose[6], pose[3]) };
      }
      const v = new Vector3();
      for (const key of s.keys) if (MOVES[key]) v.add(new Vector3(...MOVES[key]));
      s.wrist.position.addScaledVector(v, SPEED * dt);
      const turn = (axis: [number, number, number], sign: number) =>
        s.wrist!.rotation.multiply(new Quaternion().setFromAxisAngle(new Vector3(...axis), sign * TURN * dt));
      if (s.keys.has('j')) turn([1, 0, 0], 1);
      if (s.keys.has('l')) turn([1, 0, 0], -1);
      if (s.keys.has('i')) turn([0, 1, 0], 1);
      if (s.keys.has('k')) turn([0, 1, 0], -1);
      s.grip = Math.max(0, Math.min(1, s.grip + (s.keys.has(' ') ? 3 : -3) * dt));
      syntheticHandJoints(s.wrist, s.grip, right);
      const sent = activeSocket()?.send(
        encodeHandFrame({ seq: s.seq++, time: now / 1000, leftTracked: false, rightTracked: true, headTracked: true, inputKind: InputKind.HANDS, head: HEAD, left, right }),
      );
      const t = teleopStore.getState();
      t.patch({ input: 'hands', rightTracked: true, handFramesSent: t.handFramesSent + (sent ? 1 : 0), notices: [] });
    }, 1000 / 30);
    return () => {
      clearInterval(timer);
      window.removeEventListener('keydown', down);
      window.removeEventListener('keyup', up);
      s.keys.clear();
      s.wrist = null;
    };
  }, [enabled, sessionId]);

  return (
    <section className="panel desktop-driver" data-testid="desktop-driver">
      <label>
        <input type="checkbox" checked={enabled} onChange={(e) => setEnabled(e.target.checked)} data-testid="drive-keyboard" /> drive the robot
        with the keyboard
      </label>
      {enabled && <p className="muted">W/S A/D E/Q move, I/K J/L turn, hold space to grip</p>}
    </section>
  );
}
