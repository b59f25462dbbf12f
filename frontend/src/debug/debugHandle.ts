import { connectionStore } from '../state/connectionStore';
import { latestPose, poseStore } from '../state/poseStore';
import { sceneStore } from '../state/sceneStore';
import { xrStatusStore } from '../state/xrStatusStore';
import { teleopStore } from '../state/teleopStore';
import { playbackStore } from '../desktop/playback';
import { xrFromMujoco } from '../xr/xrFrame';
import type { DebugHandle } from './debugHandleTypes';

export type { DebugHandle };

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
