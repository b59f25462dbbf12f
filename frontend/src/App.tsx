import { Canvas } from '@react-three/fiber';
import { useCallback, useEffect, useState, type ComponentType, type ReactNode } from 'react';
import { sceneGlbUrl } from './api/sessions';
import { SceneView } from './scene/SceneView';
import { connectionStore, useConnection } from './state/connectionStore';
import { FatalMessage } from './ui/FatalMessage';
import { StatusPanel } from './ui/StatusPanel';
import { VrEntry } from './ui/VrEntry';
import { checkVrSupport } from './xr/xrSupport';

interface VrModule {
  VrRoot: ComponentType<{ children: ReactNode }>;
  enterVr: () => Promise<XRSession | undefined>;
}

/** The operator page: the scene canvas under a small HTML overlay. */
export function App() {
  const status = useConnection((s) => s.status);
  const sceneId = useConnection((s) => s.sceneId);
  const sessionId = useConnection((s) => s.sessionId);
  const [vr, setVr] = useState<VrModule | null>(null);

  useEffect(() => {
    let live = true;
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
  }, []);

  const enter = useCallback(() => {
    vr?.enterVr().catch((err: unknown) => connectionStore.getState().reportError(`could not enter VR: ${String(err)}`));
  }, [vr]);

  if (status === 'failed') return <FatalMessage />;

  const scene = sessionId ? <SceneView glbUrl={sceneGlbUrl(sceneId)} /> : null;
  return (
    <>
      <Canvas className="scene-canvas" shadows="percentage" dpr={[1, 2]} camera={{ fov: 50, near: 0.02, far: 60, position: [1.2, 1.4, 1.8] }}>
        {vr ? <vr.VrRoot>{scene}</vr.VrRoot> : scene}
      </Canvas>
      <div className="overlay">
        <StatusPanel />
        <VrEntry onEnter={enter} ready={vr !== null} />
      </div>
    </>
  );
}
