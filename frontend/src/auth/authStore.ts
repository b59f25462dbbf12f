/**
 * Who is signed in, as the page knows it: loaded from GET /api/auth/me at start, set by a login or a headset's
 * pairing code, cleared by logout or by any 401 (the session expired or was revoked: the login view says so).
 */
import { create } from 'zustand';
import type { Role } from './roles';

export interface SignedInUser {
  id: string;
  name: string;
  role: Role;
}

export type AuthState =
  | { status: 'loading'; user: null; message: null }
  | { status: 'signed-out'; user: null; message: string | null }
  | { status: 'signed-in'; user: SignedInUser; message: null };

interface AuthActions {
  signedIn: (user: SignedInUser) => void;
  signedOut: (message?: string | null) => void;
  /** A 401 from any request: the session is gone. */
  expired: () => void;
}

export const SESSION_EXPIRED = 'Your session expired or was signed out: sign in again.';

export const authStore = create<AuthState & AuthActions>()((set, get) => ({
  status: 'loading',
  user: null,
  message: null,
  signedIn: (user) => set({ status: 'signed-in', user, message: null }),
  signedOut: (message = null) => set({ status: 'signed-out', user: null, message }),
  expired: () => {
    if (get().status === 'signed-in') set({ status: 'signed-out', user: null, message: SESSION_EXPIRED });
  },
}));

export const useAuth = authStore;
