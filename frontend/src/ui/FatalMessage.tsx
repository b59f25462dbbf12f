import { useEffect, useState } from 'react';
import { listScenes, type SceneSummary } from '../api/scenes';
import { useConnection } from '../state/connectionStore';

/** Shown instead of the scene when the session could not be created (unknown scene, server down). */
export function FatalMessage() {
  const lastError = useConnection((s) => s.lastError);
  const [scenes, setScenes] = useState<SceneSummary[]>([]);

  useEffect(() => {
    const abort = new AbortController();
    listScenes(abort.signal).then(setScenes, () => setScenes([]));
    return () => abort.abort();
  }, []);

  return (
    <main className="fatal" role="alert" data-testid="fatal-error">
      <h1>The scene could not be opened</h1>
      <p>{lastError}</p>
      {scenes.length > 0 && (
        <p className="muted">
          Scenes on this server:{' '}
          {scenes.map((scene, i) => (
            <span key={scene.id}>
              {i > 0 && ', '}
              <a href={`/?scene=${encodeURIComponent(scene.id)}`}>{scene.name || scene.id}</a>
            </span>
          ))}
        </p>
      )}
    </main>
  );
}
