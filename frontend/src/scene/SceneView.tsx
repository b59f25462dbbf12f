import { Component, Suspense, type ReactNode } from 'react';
import { sceneStore } from '../state/sceneStore';
import { BodyPoses } from './BodyPoses';
import { CameraRig } from './CameraRig';
import { RobotHandOverlay } from './RobotHandOverlay';
import { SceneModel } from './SceneModel';
import { Stage } from './Stage';

/** Everything inside the canvas: stage, the scene GLB, pose application, camera. */
export function SceneView({ glbUrl }: { glbUrl: string }) {
  return (
    <>
      <Stage />
      <SceneErrorBoundary>
        <Suspense fallback={null}>
          <SceneModel url={glbUrl} />
        </Suspense>
      </SceneErrorBoundary>
      <BodyPoses />
      <RobotHandOverlay />
      <CameraRig />
    </>
  );
}

/** A GLB that fails to load becomes a message in the status panel, not a blank page. */
class SceneErrorBoundary extends Component<{ children: ReactNode }, { failed: boolean }> {
  state = { failed: false };

  static getDerivedStateFromError() {
    return { failed: true };
  }

  componentDidCatch(error: unknown) {
    const message = error instanceof Error ? error.message : String(error);
    sceneStore.getState().setLoadError(`could not load the scene model: ${message}`);
  }

  render() {
    return this.state.failed ? null : this.props.children;
  }
}
