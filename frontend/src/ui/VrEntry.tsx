import { useXrStatus } from '../state/xrStatusStore';

/** "Enter VR" where immersive-vr is supported, otherwise the reason it is not. */
export function VrEntry({ ready, onEnter }: { ready: boolean; onEnter: () => void }) {
  const supported = useXrStatus((s) => s.supported);
  const reason = useXrStatus((s) => s.reason);
  const mode = useXrStatus((s) => s.mode);
  if (supported === null) return <p className="panel vr-entry muted">{reason}</p>;
  if (!supported) {
    return (
      <p className="panel vr-entry muted" data-testid="vr-unavailable">
        {reason}
      </p>
    );
  }
  if (mode !== null) return <p className="panel vr-entry" data-testid="vr-presenting">in VR ({mode})</p>;
  return (
    <button type="button" className="panel vr-entry enter-vr" onClick={onEnter} disabled={!ready} data-testid="enter-vr">
      Enter VR
    </button>
  );
}
