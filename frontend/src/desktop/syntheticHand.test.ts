import { Quaternion, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';
import { HAND_FLOATS } from '../protocol/frames';
import { syntheticHandJoints } from './syntheticHand';

describe('syntheticHandJoints', () => {
  it('places an open hand at the wrist, fingers along the hand x axis', () => {
    const joints = syntheticHandJoints({ position: new Vector3(0.2, 0, 1), rotation: new Quaternion() });
    expect(joints).toHaveLength(HAND_FLOATS);
    Array.from(joints.slice(0, 3)).forEach((v, i) => expect(v).toBeCloseTo([0.2, 0, 1][i], 6));
    const middleTip = 14 * 7;
    expect(joints[middleTip]).toBeCloseTo(0.2 + 0.099 + 0.048 + 0.028 + 0.02, 5);
    // WebXR convention: the joint's -Z is the bone direction (+x here)
    const qj = new Quaternion(joints[4], joints[5], joints[6], joints[3]);
    const minusZ = new Vector3(0, 0, -1).applyQuaternion(qj);
    expect(minusZ.x).toBeCloseTo(1, 5);
  });

  it('curls the fingers towards the palm with grip', () => {
    const open = syntheticHandJoints({ position: new Vector3(), rotation: new Quaternion() });
    const closed = syntheticHandJoints({ position: new Vector3(), rotation: new Quaternion() }, 1);
    const tip = 9 * 7; // index tip
    expect(closed[tip]).toBeLessThan(open[tip]);
    expect(closed[tip + 2]).toBeLessThan(-0.02);
  });
});
