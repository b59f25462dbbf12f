import { XRSpace } from '@react-three/xr';
import { HAND_JOINTS } from '../protocol/frames';

const TIPS = new Set(['thumb-tip', 'index-finger-tip', 'middle-finger-tip', 'ring-finger-tip', 'pinky-finger-tip']);

/** Our own tracked-hand visual: one small sphere per WebXR joint (no model download). */
export function JointHand() {
  return (
    <>
      {HAND_JOINTS.map((joint) => (
        <XRSpace key={joint} space={joint}>
          <mesh>
            <sphereGeometry args={[joint === 'wrist' ? 0.014 : TIPS.has(joint) ? 0.008 : 0.006, 10, 8]} />
            <meshStandardMaterial color={TIPS.has(joint) ? '#2f7de1' : '#f0c8a0'} />
          </mesh>
        </XRSpace>
      ))}
    </>
  );
}
