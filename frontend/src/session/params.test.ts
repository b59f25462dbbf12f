import { describe, expect, it } from 'vitest';
import { pageRequest } from './params';

describe('pageRequest', () => {
  it('reads a plain scene, a task session and a playback', () => {
    expect(pageRequest('')).toMatchObject({ kind: 'session', body: { scene_id: 'tabletop' } });
    expect(pageRequest('?task=valve&seed=3&time_limit=90&desktop=1')).toMatchObject({
      kind: 'session',
      forceDesktop: true,
      body: { task: 'valve', embodiment: 'xhand_right', difficulty: 'default', mode: 'teleop', seed: 3, time_limit: 90 },
    });
    expect(pageRequest(`?playback=${'a'.repeat(32)}`)).toEqual({ kind: 'playback', episodeId: 'a'.repeat(32), forceDesktop: true });
  });

  it('gives a message for values that cannot be right', () => {
    expect(pageRequest('?task=valve&difficulty=extreme')).toMatchObject({ kind: 'invalid', message: expect.stringContaining('difficulty') });
    expect(pageRequest('?task=valve&seed=-1')).toMatchObject({ kind: 'invalid' });
    expect(pageRequest('?task=valve&mode=takeover')).toMatchObject({ kind: 'invalid', message: expect.stringContaining('episode') });
    expect(pageRequest('?task=valve&checkpoint=runs/valve/policy.pt')).toMatchObject({ kind: 'invalid', message: expect.stringContaining('intervention') });
    expect(pageRequest('?task=valve&mode=intervention&checkpoint=runs/valve/policy.pt')).toMatchObject({
      kind: 'session', body: { mode: 'intervention', checkpoint: 'runs/valve/policy.pt' } });
    expect(pageRequest('?playback=nope')).toMatchObject({ kind: 'invalid' });
  });
});
