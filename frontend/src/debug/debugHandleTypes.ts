/**
 * The shape of `window.__vrdagger` (installed by `installDebugHandle`), with no imports of its own so that the
 * Playwright suite (e2e/) can type the page's handle from this one declaration.
 */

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
