/** The page's account actions over the API: who am I, sign in, sign a headset in by code, sign out, pairing codes. */
import { api, detailMessage, unwrap } from '../api/client';
import { authStore, type SignedInUser } from './authStore';

function toUser(me: { user: { id: string; name: string; role: SignedInUser['role'] } }): SignedInUser {
  return { id: me.user.id, name: me.user.name, role: me.user.role };
}

/** At start: the current session's user, or the login view (a network failure says so too). */
export async function loadCurrentUser(): Promise<void> {
  try {
    const result = await api.GET('/api/auth/me');
    if (result.data) authStore.getState().signedIn(toUser(result.data));
    else authStore.getState().signedOut(result.response.status === 401 ? null : detailMessage(result.error, result.response));
  } catch (error) {
    authStore.getState().signedOut(`cannot reach the server: ${String(error)}`);
  }
}

/** Sign in with name and password; the error message says what went wrong (wrong password, too many tries). */
export async function signIn(name: string, password: string): Promise<string | null> {
  const result = await api.POST('/api/auth/login', { body: { name, password } });
  if (!result.data) return detailMessage(result.error, result.response);
  authStore.getState().signedIn(toUser(result.data));
  return null;
}

/** The headset's side of pairing: the 6 digits from the laptop sign it in. */
export async function claimPairingCode(code: string): Promise<string | null> {
  const result = await api.POST('/api/auth/pair', { body: { code } });
  if (!result.data) return detailMessage(result.error, result.response);
  authStore.getState().signedIn(toUser(result.data));
  return null;
}

export async function signOut(): Promise<void> {
  await api.POST('/api/auth/logout');
  authStore.getState().signedOut('You signed out.');
}

export interface Pairing {
  id: string;
  code: string;
  expiresAt: Date;
}

export async function startPairing(): Promise<Pairing> {
  const data = unwrap(await api.POST('/api/pairing'));
  return { id: data.id, code: data.code, expiresAt: new Date(data.expires_at) };
}

export async function pairingState(id: string): Promise<'waiting' | 'paired' | 'expired' | 'revoked'> {
  return unwrap(await api.GET('/api/pairing/{pairing_id}', { params: { path: { pairing_id: id } } })).state;
}

export async function revokePairing(id: string): Promise<void> {
  const result = await api.DELETE('/api/pairing/{pairing_id}', { params: { path: { pairing_id: id } } });
  if (!result.response.ok) throw new Error(detailMessage(result.error, result.response));
}
