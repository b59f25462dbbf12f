import { useConnection } from '../state/connectionStore';
import { usePoseStore } from '../state/poseStore';
import { useSceneStore } from '../state/sceneStore';

const STATUS_TEXT: Record<string, string> = {
  starting: 'starting session',
  connecting: 'connecting',
  connected: 'connected',
  reconnecting: 'reconnecting',
  closed: 'session closed',
  failed: 'failed',
};

/** Small HTML overlay: connection state, scene, bodies, latency, sim time, last error. */
export function StatusPanel() {
  const status = useConnection((s) => s.status);
  const sceneId = useConnection((s) => s.sceneId);
  const latency = useConnection((s) => s.latencyMs);
  const lastError = useConnection((s) => s.lastError);
  const errorCount = useConnection((s) => s.errorCount);
  const bodies = usePoseStore((s) => s.bodies.length);
  // Rounded in the selector: the panel re-renders at 10 Hz, not at the POSES rate.
  const simTime = usePoseStore((s) => Math.floor(s.simTime * 10) / 10);
  const loadError = useSceneStore((s) => s.loadError);

  return (
    <section className="panel status-panel" aria-label="session status" data-testid="status-panel">
      <div className="row">
        <span className={`dot dot-${status}`} aria-hidden />
        <strong data-testid="status">{STATUS_TEXT[status] ?? status}</strong>
      </div>
      <dl>
        <dt>scene</dt>
        <dd data-testid="scene-id">{sceneId || '-'}</dd>
        <dt>bodies</dt>
        <dd data-testid="bodies">{bodies}</dd>
        <dt>latency</dt>
        <dd data-testid="latency">{latency === null ? '-' : `${latency.toFixed(1)} ms`}</dd>
        <dt>sim time</dt>
        <dd data-testid="sim-time">{simTime.toFixed(1)} s</dd>
      </dl>
      {(lastError || loadError) && (
        <p className="error" role="alert" data-testid="last-error">
          {loadError ?? lastError}
          {errorCount > 1 && <span className="count"> ({errorCount} errors)</span>}
        </p>
      )}
    </section>
  );
}
