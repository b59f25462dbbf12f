import { beforeEach, describe, expect, it } from 'vitest';
import { latestPose, poseStore } from './poseStore';

describe('poseStore', () => {
  beforeEach(() => poseStore.setState({ bodies: [], poses: new Float32Array(0), seq: -1, simTime: 0 }));

  it('gives the latest pose by body name', () => {
    poseStore.getState().setBodies(['world', 'hand'], 60);
    expect(latestPose('hand')).toBeNull();
    poseStore.getState().setPoses(1, 0.5, new Float32Array([0, 0, 0, 1, 0, 0, 0, 0.5, 0.25, 1, 1, 0, 0, 0]));
    expect(latestPose('hand')).toEqual([0.5, 0.25, 1, 1, 0, 0, 0]);
    expect(latestPose('cube')).toBeNull();
    expect(poseStore.getState().simTime).toBe(0.5);
  });

  it('drops a POSES frame that does not match the HELLO body list', () => {
    poseStore.getState().setBodies(['world', 'hand'], 60);
    poseStore.getState().setPoses(1, 0.5, new Float32Array(7));
    expect(poseStore.getState().seq).toBe(-1);
  });

  it('keeps the same body array when HELLO repeats it (reconnect)', () => {
    poseStore.getState().setBodies(['world', 'hand'], 60);
    const first = poseStore.getState().bodies;
    poseStore.getState().setBodies(['world', 'hand'], 60);
    expect(poseStore.getState().bodies).toBe(first);
  });
});
