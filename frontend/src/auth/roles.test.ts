import { describe, expect, it } from 'vitest';
import { canSee } from './roles';

describe('views by role', () => {
  it('lets each role see its own views and those below', () => {
    expect(canSee('operator', 'operator')).toBe(true);
    expect(canSee('operator', 'manager')).toBe(false);
    expect(canSee('manager', 'operator')).toBe(true);
    expect(canSee('admin', 'manager')).toBe(true);
    expect(canSee('manager', 'admin')).toBe(false);
  });

  it('shows nothing to nobody', () => {
    expect(canSee(null, 'operator')).toBe(false);
    expect(canSee('intruder', 'operator')).toBe(false);
  });
});
