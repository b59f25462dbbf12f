import { describe, expect, it } from 'vitest';
import { CSRF_HEADER, csrfHeader, readCookie } from './csrf';

describe('the CSRF header', () => {
  const cookies = 'other=1; vrdagger_csrf=abc%3D123; last=x';

  it('reads one cookie of many', () => {
    expect(readCookie(cookies, 'vrdagger_csrf')).toBe('abc=123');
    expect(readCookie(cookies, 'missing')).toBeNull();
  });

  it('goes on state-changing requests only', () => {
    expect(csrfHeader('POST', cookies)).toEqual({ [CSRF_HEADER]: 'abc=123' });
    expect(csrfHeader('delete', cookies)).toEqual({ [CSRF_HEADER]: 'abc=123' });
    expect(csrfHeader('GET', cookies)).toEqual({});
  });

  it('is left out without a session', () => {
    expect(csrfHeader('POST', 'other=1')).toEqual({});
  });
});
