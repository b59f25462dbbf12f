/**
 * CSRF: the server gives a cookie session a token in the `vrdagger_csrf` cookie (readable by the page, unlike the
 * session cookie) and refuses a state-changing request that does not send it back in the X-CSRF-Token header.
 * Another site's page can make the browser send the cookies, but it cannot read this one to copy it.
 */
export const CSRF_COOKIE = 'vrdagger_csrf';
export const CSRF_HEADER = 'X-CSRF-Token';
const SAFE_METHODS = new Set(['GET', 'HEAD', 'OPTIONS']);

/** The value of cookie `name` in a `document.cookie` string. */
export function readCookie(cookies: string, name: string): string | null {
  for (const part of cookies.split(';')) {
    const [key, ...value] = part.trim().split('=');
    if (key === name) return decodeURIComponent(value.join('='));
  }
  return null;
}

/** The header a request of `method` must carry, if any. */
export function csrfHeader(method: string, cookies: string): Record<string, string> {
  if (SAFE_METHODS.has(method.toUpperCase())) return {};
  const token = readCookie(cookies, CSRF_COOKIE);
  return token ? { [CSRF_HEADER]: token } : {};
}
