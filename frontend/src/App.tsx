import { DesktopDriver } from './desktop/DesktopDriver';
import { EpisodeList, PlaybackPanel } from './desktop/EpisodePanel';
import { InWorldPanel } from './scene/InWorldPanel';
import { SceneCanvas } from './scene/SceneCanvas';
import { SceneView } from './scene/SceneView';
import type { PageRequest } from './session/params';
import { useConnection } from './state/connectionStore';
import { useSceneStore } from './state/sceneStore';
import { useXrStatus } from './state/xrStatusStore';
import { FatalMessage } from './ui/FatalMessage';
import { StatusPanel } from './ui/StatusPanel';
import { TeleopPanel } from './ui/TeleopPanel';
import { VrEntry } from './ui/VrEntry';
import { useVrModule } from './xr/useVrModule';

/** The operator page: the scene canvas under a small HTML overlay; VR where the browser has it, desktop mode otherwise. */
export function App({ request }: { request: PageRequest }) {
  const status = useConnection((s) => s.status);
  const glbUrl = useSceneStore((s) => s.glbUrl);
  const presenting = useXrStatus((s) => s.mode !== null);
  const forceDesktop = request.kind !== 'invalid' && request.forceDesktop;
  const teleop = request.kind === 'session' && request.body.task !== undefined && request.body.task !== null;
  const { vr, enter } = useVrModule(forceDesktop);

  if (status === 'failed') return <FatalMessage />;

  const scene = glbUrl ? (
    <>
      <SceneView glbUrl={glbUrl} />
      {teleop && <InWorldPanel />}
    </>
  ) : null;
  return (
    <>
      <SceneCanvas vr={vr}>{scene}</SceneCanvas>
      <div className="overlay">
        <StatusPanel />
        {request.kind !== 'playback' && <VrEntry onEnter={enter} ready={vr !== null} />}
        {teleop && <TeleopPanel />}
        {teleop && !presenting && !vr && <DesktopDriver />}
        {request.kind === 'playback' && <PlaybackPanel />}
        {!presenting && !vr && request.kind !== 'invalid' && <EpisodeList />}
      </div>
    </>
  );
}
