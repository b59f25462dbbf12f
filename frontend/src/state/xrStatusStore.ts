import { createStore } from 'zustand/vanilla';
import { useStore } from 'zustand';

/**
 * What the page knows about WebXR, in the main chunk: the XR chunk (xr/vrSession) writes it, the overlay
 * and the debug handle read it without importing any XR code.
 */
export interface XrStatus {
  /** null while checking. */
  supported: boolean | null;
  /** Why VR is or is not available, shown on the page. */
  reason: string;
  /** The immersive session mode while one runs, else null. */
  mode: XRSessionMode | null;
  /** Tracked hands in the running session. */
  hands: number;
}

export const xrStatusStore = createStore<XrStatus>()(() => ({
  supported: null,
  reason: 'checking WebXR...',
  mode: null,
  hands: 0,
}));

export function useXrStatus<T>(selector: (state: XrStatus) => T): T {
  return useStore(xrStatusStore, selector);
}
