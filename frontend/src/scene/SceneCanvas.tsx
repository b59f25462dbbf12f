import { Canvas } from '@react-three/fiber';
import type { ReactNode } from 'react';
import type { VrModule } from '../xr/useVrModule';

/** The full-page scene canvas of the operator and review views; inside the XR root once the XR chunk is loaded. */
export function SceneCanvas({ vr, children }: { vr: VrModule | null; children: ReactNode }) {
  return (
    <Canvas className="scene-canvas" shadows="percentage" dpr={[1, 2]} camera={{ fov: 50, near: 0.02, far: 60, position: [1.2, 1.4, 1.8] }}>
      {vr ? <vr.VrRoot>{children}</vr.VrRoot> : children}
    </Canvas>
  );
}
