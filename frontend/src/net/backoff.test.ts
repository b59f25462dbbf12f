import { describe, expect, it } from 'vitest';
import { backoffDelay } from './backoff';

describe('backoffDelay', () => {
  it('doubles up to the cap, with jitter between half and full', () => {
    const max = (attempt: number) => backoffDelay(attempt, { baseMs: 250, maxMs: 5000, random: () => 1 });
    const min = (attempt: number) => backoffDelay(attempt, { baseMs: 250, maxMs: 5000, random: () => 0 });
    expect([0, 1, 2, 3, 4, 5, 10].map(max)).toEqual([250, 500, 1000, 2000, 4000, 5000, 5000]);
    expect(min(2)).toBe(500);
  });
});
