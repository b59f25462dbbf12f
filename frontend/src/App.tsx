import { Canvas } from '@react-three/fiber';
import { useCallback, useEffect, useState, type ComponentType, type ReactNode } from 'react';
import { DesktopDriver } from './desktop/DesktopDriver';
import { EpisodeList, PlaybackPanel } from './desktop/EpisodePanel';
import { InWorldPanel } from './scene/InWorldPanel';
import { SceneView } from './scene/SceneView';
import type { PageRequest } from './session/params';
import { connectionStore, useConnection } from './state/connectionStore';
import { useSceneStore } from './state/sceneStore';
import { useXrStatus, xrStatusStore } from './state/xrStatusStore';
import { FatalMessage } from './ui/FatalMessage';
import { StatusPanel } from './ui/StatusPanel';
import { TeleopPanel } from './ui/TeleopPanel';
import { VrEntry } from './ui/VrEntry';
import { checkVrSupport } from './xr/xrSupport';

interface VrModule {
  VrRoot: ComponentType<{ children: ReactNode }>;
  enterVr: () => Promise<XRSession | undefined>;
}

/** The operator page: the scene canvas under a small HTML overlay; VR where the browser has it, desktop mode otherwise. */
export function App({ request }: { request: PageRequest }) {
  const status = useConnection((s) => s.status);
  const glbUrl = useSceneStore((s) => s.glbUrl);
  const presenting = useXrStatus((s) => s.mode !== null);
  const [vr, setVr] = useState<VrModule | null>(null);
  const forceDesktop = request.kind !== 'invalid' && request.forceDesktop;
  const teleop = request.kind === 'session' && request.body.task !== undefined && request.body.task !== null;

  useEffect(() => {
    let live = true;
    if (forceDesktop) {
      xrStatusStore.setState({ supported: false, reason: 'desktop mode (asked for in the address)' });
      return;
    }
    checkVrSupport().then(async (support) => {
      // The XR code is a separate chunk, fetched only where it can be used.
      if (live && support.supported) {
        const module = await import('./xr/vrSession');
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

  if (status === 'failed') return <FatalMessage />;

  const scene = glbUrl ? (
    <>
      <SceneView glbUrl={glbUrl} />
      {teleop && <InWorldPanel />}
    </>
  ) : null;
  return (
    <>
      <Canvas className="scene-canvas" shadows="percentage" dpr={[1, 2]} camera={{ fov: 50, near: 0.02, far: 60, position: [1.2, 1.4, 1.8] }}>
        {vr ? <vr.VrRoot>{scene}</vr.VrRoot> : scene}
      </Canvas>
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
