import { Matrix4, Quaternion, Vector3 } from 'three';
import { HAND_FLOATS, HAND_JOINTS, POSE_FLOATS, writePose } from '../protocol/frames';

/**
 * A synthetic right hand for desktop mode, in the WebXR joint layout: an open hand template in the hand
 * frame (+x distal, +y radial/thumb side, +z dorsal; the one of `backend/vrdagger/teleop/synthetic_hand.py`),
 * curled by `grip` in [0, 1], placed at a wrist pose in the MuJoCo world. Joint orientations follow WebXR
 * (-Z along the bone, +Y dorsal): the hand rotation times WEBXR_FROM_HAND.
 */
const TEMPLATE: Record<string, [number, number, number]> = {
  wrist: [0, 0, 0],
  'thumb-metacarpal': [0.022, 0.03, -0.006],
  'thumb-phalanx-proximal': [0.046, 0.062, -0.006],
  'thumb-phalanx-distal': [0.066, 0.089, -0.006],
  'thumb-tip': [0.086, 0.116, -0.006],
};
const FINGERS: [string, number, number, [number, number, number]][] = [
  ['index', 0.027, 0.096, [0.045, 0.025, 0.02]],
  ['middle', 0.005, 0.099, [0.048, 0.028, 0.02]],
  ['ring', -0.017, 0.095, [0.045, 0.025, 0.019]],
  ['pinky', -0.037, 0.087, [0.036, 0.02, 0.017]],
];
for (const [f, y, x0, lens] of FINGERS) {
  TEMPLATE[`${f}-finger-metacarpal`] = [0.02, 0.4 * y, 0];
  TEMPLATE[`${f}-finger-phalanx-proximal`] = [x0, y, 0];
  TEMPLATE[`${f}-finger-phalanx-intermediate`] = [x0 + lens[0], y, 0];
  TEMPLATE[`${f}-finger-phalanx-distal`] = [x0 + lens[0] + lens[1], y, 0];
  TEMPLATE[`${f}-finger-tip`] = [x0 + lens[0] + lens[1] + lens[2], y, 0];
}
/** columns X = -y, Y = z, Z = -x of the hand frame */
const WEBXR_FROM_HAND = new Quaternion().setFromRotationMatrix(new Matrix4().set(0, 0, -1, 0, -1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 1));

export interface WristPose {
  position: Vector3;
  /** hand frame -> world */
  rotation: Quaternion;
}

const local = new Vector3();
const q = new Quaternion();

/** (25 x 7) joint poses (px, py, pz, qw, qx, qy, qz), MuJoCo world. */
export function syntheticHandJoints(wrist: WristPose, grip = 0, out = new Float32Array(HAND_FLOATS)): Float32Array {
  q.copy(wrist.rotation).multiply(WEBXR_FROM_HAND);
  HAND_JOINTS.forEach((joint, i) => {
    const [x, y, z] = TEMPLATE[joint];
    local.set(x, y, z);
    if (grip > 0 && !joint.startsWith('thumb') && joint !== 'wrist' && !joint.endsWith('metacarpal')) {
      // curl about the knuckle: distal joints move towards the palm (-z) and back (-x)
      const knuckle = 0.09;
      const r = Math.max(0, x - knuckle);
      const angle = grip * 1.4 * (r / 0.08);
      local.set(knuckle + r * Math.cos(angle), y, -r * Math.sin(angle));
    } else if (grip > 0 && joint.startsWith('thumb') && joint !== 'thumb-metacarpal') {
      local.y -= grip * 0.03 * (x / 0.086);
      local.z -= grip * 0.02;
    }
    local.applyQuaternion(wrist.rotation).add(wrist.position);
    writePose(out, i * POSE_FLOATS, local, q);
  });
  return out;
}
