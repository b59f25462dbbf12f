import { xrStatusStore } from '../state/xrStatusStore';

/** Whether this browser can enter an immersive-vr session, and if not, why (shown on the page). */
export interface VrSupport {
  supported: boolean;
  reason: string;
}

export async function detectVrSupport(nav: Navigator = navigator): Promise<VrSupport> {
  if (!window.isSecureContext) {
    return { supported: false, reason: 'desktop mode: WebXR needs a secure context (https or localhost)' };
  }
  const xr = (nav as Navigator & { xr?: XRSystem }).xr;
  if (!xr) return { supported: false, reason: 'desktop mode: this browser has no WebXR (navigator.xr)' };
  try {
    if (await xr.isSessionSupported('immersive-vr')) return { supported: true, reason: 'immersive-vr available' };
    return { supported: false, reason: 'desktop mode: no immersive-vr device is available' };
  } catch (err) {
    return { supported: false, reason: `desktop mode: immersive-vr check failed (${String(err)})` };
  }
}

/** Check once and record the answer in the XR status store. */
export async function checkVrSupport(): Promise<VrSupport> {
  const support = await detectVrSupport();
  xrStatusStore.setState({ supported: support.supported, reason: support.reason });
  return support;
}
