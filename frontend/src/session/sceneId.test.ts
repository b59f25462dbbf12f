import { describe, expect, it } from 'vitest';
import { sceneIdFromSearch } from './sceneId';

describe('sceneIdFromSearch', () => {
  it('reads ?scene= and defaults to tabletop', () => {
    expect(sceneIdFromSearch('')).toBe('tabletop');
    expect(sceneIdFromSearch('?scene=')).toBe('tabletop');
    expect(sceneIdFromSearch('?scene=valve')).toBe('valve');
    expect(sceneIdFromSearch('?x=1&scene=a%20b')).toBe('a b');
  });
});
