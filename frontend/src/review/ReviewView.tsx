import { useEffect } from 'react';
import { DesktopDriver } from '../desktop/DesktopDriver';
import { InWorldPanel } from '../scene/InWorldPanel';
import { SceneCanvas } from '../scene/SceneCanvas';
import { SceneView } from '../scene/SceneView';
import { useSceneStore } from '../state/sceneStore';
import { useXrStatus } from '../state/xrStatusStore';
import { StatusPanel } from '../ui/StatusPanel';
import { TeleopPanel } from '../ui/TeleopPanel';
import { VrEntry } from '../ui/VrEntry';
import { useVrModule } from '../xr/useVrModule';
import { closeRound, openRound } from './reviewFlow';
import { ReviewPanel } from './ReviewPanel';
import { useReview } from './reviewStore';
import { VrReviewPanel } from './VrReviewPanel';

/**
 * A round's review, in VR or on the desktop: the failed rollout's snippets replay in the scene (orbit camera on
 * the desktop, any angle in the headset) and as videos; a pick starts the takeover in the same scene, with the
 * ghost hand and the gate, and the next failed rollout follows its correction.
 */
export default function ReviewView({ roundId }: { roundId: string }) {
  const glbUrl = useSceneStore((s) => s.glbUrl);
  const takeover = useReview((s) => s.takeover !== null);
  const presenting = useXrStatus((s) => s.mode !== null);
  const forceDesktop = new URLSearchParams(window.location.search).has('desktop');
  const { vr, enter } = useVrModule(forceDesktop);

  useEffect(() => {
    void openRound(roundId);
    return closeRound;
  }, [roundId]);

  const scene = glbUrl ? (
    <>
      <SceneView glbUrl={glbUrl} />
      {takeover ? <InWorldPanel /> : <VrReviewPanel />}
    </>
  ) : null;
  return (
    <>
      <SceneCanvas vr={vr}>{scene}</SceneCanvas>
      <div className="overlay review-overlay">
        <StatusPanel />
        <VrEntry onEnter={enter} ready={vr !== null} />
        <ReviewPanel />
        {takeover && <TeleopPanel />}
        {takeover && !presenting && !vr && <DesktopDriver />}
      </div>
    </>
  );
}
