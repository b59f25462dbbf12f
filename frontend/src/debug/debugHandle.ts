import { connectionStore } from '../state/connectionStore';
import { latestPose, poseStore } from '../state/poseStore';
import { sceneStore } from '../state/sceneStore';
import { xrStatusStore } from '../state/xrStatusStore';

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
  };
  Object.defineProperty(target, '__vrdagger', { value: Object.freeze(handle), writable: false, configurable: true });
}
