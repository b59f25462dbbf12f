import { createStore } from 'zustand/vanilla';
import { useStore } from 'zustand';

export type ConnectionStatus =
  | 'starting' // creating the session
  | 'connecting' // first socket open in progress
  | 'connected' // HELLO received
  | 'reconnecting' // socket dropped, waiting to retry
  | 'closed' // the server ended the session (no retry)
  | 'failed'; // the session could not be created

/** Where the page stands with its session: small, re-rendered on change only. */
export interface ConnectionState {
  status: ConnectionStatus;
  sceneId: string;
  sessionId: string | null;
  websocketPath: string | null;
  /** Latest PING round trip in milliseconds. */
  latencyMs: number | null;
  /** Last error, from REST, an ERROR frame, a decode failure or a close. */
  lastError: string | null;
  /** ERROR frames received in this page. */
  errorCount: number;
  reconnects: number;
  patch: (values: Partial<Omit<ConnectionState, 'patch' | 'reportError'>>) => void;
  reportError: (message: string) => void;
}

export const connectionStore = createStore<ConnectionState>()((set) => ({
  status: 'starting',
  sceneId: '',
  sessionId: null,
  websocketPath: null,
  latencyMs: null,
  lastError: null,
  errorCount: 0,
  reconnects: 0,
  patch: (values) => set(values),
  reportError: (message) => set((s) => ({ lastError: message, errorCount: s.errorCount + 1 })),
}));

export function useConnection<T>(selector: (state: ConnectionState) => T): T {
  return useStore(connectionStore, selector);
}
