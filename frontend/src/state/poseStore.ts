import { createStore } from 'zustand/vanilla';
import { useStore } from 'zustand';
import { POSE_FLOATS } from '../protocol/frames';

/**
 * Latest body poses from the session socket. Written at the POSES rate; the scene reads it with
 * `poseStore.getState()` inside `useFrame` (transient, no React re-render per frame).
 */
export interface PoseState {
  /** Body names in POSES order (from HELLO). */
  bodies: string[];
  /** Flat bodies.length x 7 floats, (px, py, pz, qw, qx, qy, qz) in the MuJoCo world frame. */
  poses: Float32Array;
  /** Sequence number of the latest POSES frame, -1 before the first. */
  seq: number;
  /** Simulation time of the latest POSES frame (s). */
  simTime: number;
  rateHz: number;
  setBodies: (bodies: string[], rateHz: number) => void;
  setPoses: (seq: number, simTime: number, poses: Float32Array) => void;
}

export const poseStore = createStore<PoseState>()((set, get) => ({
  bodies: [],
  poses: new Float32Array(0),
  seq: -1,
  simTime: 0,
  rateHz: 0,
  setBodies: (bodies, rateHz) => {
    const state = get();
    const same = state.bodies.length === bodies.length && state.bodies.every((b, i) => b === bodies[i]);
    set({ bodies: same ? state.bodies : bodies, rateHz });
  },
  setPoses: (seq, simTime, poses) => {
    // A POSES frame that does not match HELLO's body list is dropped, the previous poses stay.
    if (poses.length !== get().bodies.length * POSE_FLOATS) return;
    set({ seq, simTime, poses });
  },
}));

export function usePoseStore<T>(selector: (state: PoseState) => T): T {
  return useStore(poseStore, selector);
}

/** The latest pose of one body, or null if it is unknown or no POSES frame has come yet. */
export function latestPose(name: string): number[] | null {
  const { bodies, poses, seq } = poseStore.getState();
  const index = bodies.indexOf(name);
  if (index < 0 || seq < 0) return null;
  return Array.from(poses.subarray(index * POSE_FLOATS, (index + 1) * POSE_FLOATS));
}
