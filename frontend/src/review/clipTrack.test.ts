import { describe, expect, it } from 'vitest';
import { clipToTrack } from './clipTrack';

describe('clipToTrack', () => {
  it('flattens each step to bodies x 7 floats in body order', () => {
    const a = [0, 0, 1, 1, 0, 0, 0];
    const b = [1, 2, 3, 0, 1, 0, 0];
    const track = clipToTrack({ start_step: 10, stop_step: 12, control_hz: 20, bodies: ['a', 'b'], times: [0.5, 0.55], poses: [[a, b], [b, a]] });
    expect(track.bodies).toEqual(['a', 'b']);
    expect(track.stride).toBe(1);
    expect(track.poses).toEqual([[...a, ...b], [...b, ...a]]);
    expect(track.times).toEqual([0.5, 0.55]);
  });
});
