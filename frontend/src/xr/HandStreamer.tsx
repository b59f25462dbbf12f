import { useFrame } from '@react-three/fiber';
import { useRef } from 'react';
import { Buttons, encodeHandFrame, HAND_FLOATS, HAND_JOINTS, InputKind, POSE_FLOATS } from '../protocol/frames';
import { activeSocket } from '../net/link';
import { inputNotices, teleopStore, type InputKindName } from '../state/teleopStore';
import { mujocoFromXr } from './xrFrame';

/** Controller buttons -> HAND_FRAME button bits (A/X record, B/Y pause, thumbstick press take over / hand back). */
const BUTTON_BITS: [number, number][] = [
  [4, Buttons.RECORD],
  [5, Buttons.PAUSE],
  [3, Buttons.TAKEOVER],
];

/**
 * Every XR frame: both hands' 25 joints and the head pose, converted to the MuJoCo frame, in one HAND_FRAME.
 * Detects what the peers' users report (hands lost, controllers instead of hands, empty hand data) and
 * writes it to the teleop store for the panels; pulses controller haptics from the STATE haptics.
 */
export function HandStreamer() {
  const buffers = useRef({
    head: new Float32Array(POSE_FLOATS),
    left: new Float32Array(HAND_FLOATS),
    right: new Float32Array(HAND_FLOATS),
    seq: 0,
    lastPulse: 0,
  });

  useFrame((state, _delta, frame?: XRFrame) => {
    const space = state.gl.xr.getReferenceSpace();
    if (!frame || !space) return;
    const b = buffers.current;
    const viewer = frame.getViewerPose(space);
    const headTracked = !!viewer && !viewer.emulatedPosition;
    if (viewer) mujocoFromXr(viewer.transform.position, viewer.transform.orientation, b.head);
    else b.head.set([0, 0, 0, 1, 0, 0, 0]);

    let leftTracked = false;
    let rightTracked = false;
    let handSources = 0;
    let controllers = 0;
    let empty = false;
    let buttons = 0;
    for (const source of frame.session.inputSources) {
      if (source.hand) {
        handSources++;
        const out = source.handedness === 'left' ? b.left : b.right;
        const ok = readHand(frame, source.hand, space, out);
        if (!ok) empty = true;
        if (source.handedness === 'left') leftTracked = ok;
        else if (source.handedness === 'right') rightTracked = ok;
      } else if (source.gamepad) {
        controllers++;
        for (const [index, bit] of BUTTON_BITS) if (source.gamepad.buttons[index]?.pressed) buttons |= bit;
      }
    }
    if (!leftTracked) b.left.fill(0);
    if (!rightTracked) b.right.fill(0);
    const input: InputKindName = handSources > 0 ? 'hands' : controllers > 0 ? 'controllers' : 'none';
    const bytes = encodeHandFrame({
      seq: b.seq++,
      time: performance.now() / 1000,
      leftTracked,
      rightTracked,
      headTracked,
      inputKind: input === 'hands' ? InputKind.HANDS : input === 'controllers' ? InputKind.CONTROLLERS : InputKind.NONE,
      buttons,
      head: b.head,
      left: b.left,
      right: b.right,
    });
    const sent = activeSocket()?.send(bytes) ?? false;

    const teleop = teleopStore.getState();
    const tracking = { input, leftTracked, rightTracked, headTracked, emptyHandData: empty };
    const changed = (Object.keys(tracking) as (keyof typeof tracking)[]).some((k) => teleop[k] !== tracking[k]);
    teleop.patch({
      ...tracking,
      handFramesSent: teleop.handFramesSent + (sent ? 1 : 0),
      handFramesDropped: teleop.handFramesDropped + (sent ? 0 : 1),
      ...(changed ? { notices: inputNotices({ ...teleop, ...tracking }) } : {}),
    });

    // controller vibration where the device has it: strongest fingertip contact, ~10 Hz
    const now = performance.now();
    if (controllers > 0 && now - b.lastPulse > 100) {
      const amplitude = Math.max(0, ...teleop.haptics);
      if (amplitude > 0.05) {
        b.lastPulse = now;
        for (const source of frame.session.inputSources) {
          const actuator = (source.gamepad as (Gamepad & { hapticActuators?: { pulse?: (v: number, ms: number) => void }[] }) | undefined)
            ?.hapticActuators?.[0];
          actuator?.pulse?.(Math.min(1, amplitude), 60);
        }
      }
    }
  });
  return null;
}

/** The 25 joint poses of one hand in the MuJoCo frame; false when the runtime gave none (empty hand data). */
function readHand(frame: XRFrame, hand: XRHand, space: XRReferenceSpace, out: Float32Array): boolean {
  for (let i = 0; i < HAND_JOINTS.length; i++) {
    const joint = hand.get(HAND_JOINTS[i] as XRHandJoint);
    const pose = joint ? frame.getJointPose?.(joint, space) : undefined;
    if (!pose) return false;
    const p = pose.transform.position;
    if (!Number.isFinite(p.x + p.y + p.z)) return false;
    mujocoFromXr(p, pose.transform.orientation, out, i * POSE_FLOATS);
  }
  return true;
}
