import { useCallback, useEffect, useState, type ComponentType, type ReactNode } from 'react';
import { connectionStore } from '../state/connectionStore';
import { xrStatusStore } from '../state/xrStatusStore';
import { checkVrSupport } from './xrSupport';

export interface VrModule {
  VrRoot: ComponentType<{ children: ReactNode }>;
  enterVr: () => Promise<XRSession | undefined>;
}

/**
 * The XR code (a separate chunk), fetched only where immersive-vr can be used; null until then or in desktop mode.
 * `enter` starts the VR session (a failure goes to the status panel).
 */
export function useVrModule(forceDesktop: boolean): { vr: VrModule | null; enter: () => void } {
  const [vr, setVr] = useState<VrModule | null>(null);
  useEffect(() => {
    let live = true;
    if (forceDesktop) {
      xrStatusStore.setState({ supported: false, reason: 'desktop mode (asked for in the address)' });
      return;
    }
    checkVrSupport().then(async (support) => {
      if (live && support.supported) {
        const module = await import('./vrSession');
        if (live) setVr(module);
      }
    });
    return () => {
      live = false;
    };
  }, [forceDesktop]);
  const enter = useCallback(() => {
    vr?.enterVr().catch((err: unknown) => connectionStore.getState().reportError(`could not enter VR: ${String(err)}`));
  }, [vr]);
  return { vr, enter };
}
