import { connectionStore } from '../state/connectionStore';
import { latestPose, poseStore } from '../state/poseStore';
import { sceneStore } from '../state/sceneStore';
import { xrStatusStore } from '../state/xrStatusStore';
import { teleopStore } from '../state/teleopStore';
import { playbackStore } from '../desktop/playback';
import { xrFromMujoco } from '../xr/xrFrame';

/** Read-only handle for tests and the console: `window.__vrdagger`. */
export interface DebugHandle {
  /** Body names from HELLO, in POSES order. */
  bodies: () => string[];
  /** Latest received pose of a body: [px, py, pz, qw, qx, qy, qz], MuJoCo world frame. */
  pose: (name: string) => number[] | null;
  /** The pose currently applied to the body's scene node (same layout), null before the scene loads. */
  nodePose: (name: string) => number[] | null;
  simTime: () => number;
  status: () => string;
  sceneLoaded: () => boolean;
  lastError: () => string | null;
  /** WebXR: supported (null while checking), the running session mode, tracked hands. */
  xr: () => { supported: boolean | null; mode: string | null; hands: number };
  /** Teleoperation: the latest STATE and this page's input. */
  teleop: () => {
    states: number; flags: number; mode: number; phase: number; alignmentError: number | null; recorded: number;
    ack: number; haptics: number[]; input: string; leftTracked: boolean; rightTracked: boolean; emptyHandData: boolean;
    stalled: boolean; notices: string[]; handFramesSent: number; reconnects: number; errorCount: number;
  };
  playback: () => { episodeId: string | null; step: number; nSteps: number; playing: boolean; finishedLoops: number };
  /** performance.now() when the scene was first drawn (null before). */
  sceneVisibleAt: () => number | null;
  /** A MuJoCo-world pose (px..qz) in the page's XR reference space, [px, py, pz, qx, qy, qz, qw] (tests). */
  xrFromMujoco: (pose: number[]) => number[];
}

declare global {
  interface Window {
    __vrdagger?: Readonly<DebugHandle>;
  }
}

export function installDebugHandle(target: Window = window): void {
  const handle: DebugHandle = {
    bodies: () => [...poseStore.getState().bodies],
    pose: latestPose,
    nodePose: (name) => {
      const node = sceneStore.getState().nodes.get(name);
      if (!node) return null;
      const { position: p, quaternion: q } = node;
      return [p.x, p.y, p.z, q.w, q.x, q.y, q.z];
    },
    simTime: () => poseStore.getState().simTime,
    status: () => connectionStore.getState().status,
    sceneLoaded: () => sceneStore.getState().loaded,
    lastError: () => connectionStore.getState().lastError,
    xr: () => {
      const { supported, mode, hands } = xrStatusStore.getState();
      return { supported, mode, hands };
    },
    teleop: () => {
      const t = teleopStore.getState();
      const c = connectionStore.getState();
      return {
        states: t.states, flags: t.flags, mode: t.mode, phase: t.phase,
        alignmentError: Number.isFinite(t.alignmentError) ? t.alignmentError : null, recorded: t.recorded,
        ack: t.ack, haptics: Array.from(t.haptics), input: t.input, leftTracked: t.leftTracked,
        rightTracked: t.rightTracked, emptyHandData: t.emptyHandData, stalled: t.stalled, notices: [...t.notices],
        handFramesSent: t.handFramesSent, reconnects: c.reconnects, errorCount: c.errorCount,
      };
    },
    playback: () => {
      const { episodeId, step, nSteps, playing, finishedLoops } = playbackStore.getState();
      return { episodeId, step, nSteps, playing, finishedLoops };
    },
    sceneVisibleAt: () => sceneStore.getState().visibleAt,
    xrFromMujoco: (pose) => xrFromMujoco(pose),
  };
  Object.defineProperty(target, '__vrdagger', { value: Object.freeze(handle), writable: false, configurable: true });
}
