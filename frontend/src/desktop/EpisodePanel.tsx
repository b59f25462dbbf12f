import { useEffect, useState } from 'react';
import { api, unwrap, type EpisodeSummary } from '../api/client';
import { pause, play, seek, usePlayback } from './playback';

/** Recorded episodes (newest first); each opens a playback page. */
export function EpisodeList() {
  const [items, setItems] = useState<EpisodeSummary[] | null>(null);
  const [error, setError] = useState<string | null>(null);
  useEffect(() => {
    let live = true;
    const load = () =>
      api
        .GET('/api/episodes', { params: { query: { order: 'newest', limit: 20 } } })
        .then(unwrap)
        .then((list) => live && setItems(list.items), (err: unknown) => live && setError(String(err)));
    void load();
    const id = setInterval(load, 5000);
    return () => {
      live = false;
      clearInterval(id);
    };
  }, []);
  return (
    <section className="panel episode-list" aria-label="episodes" data-testid="episode-list">
      <strong>episodes</strong>
      {error && <p className="error">{error}</p>}
      {items?.length === 0 && <p className="muted">none recorded yet</p>}
      <ul>
        {items?.map((e) => (
          <li key={e.id}>
            <a href={`/?playback=${e.id}`} data-testid={`episode-${e.id}`}>
              {e.task_id ?? e.kind} {e.id.slice(0, 8)}
            </a>{' '}
            <span className="muted">
              {e.n_steps} steps, {e.duration_s.toFixed(1)} s, {e.success === null ? 'unlabelled' : e.success ? 'success' : 'failure'}
            </span>
          </li>
        ))}
      </ul>
    </section>
  );
}

/** Transport controls of the episode being played back. */
export function PlaybackPanel() {
  const step = usePlayback((s) => s.step);
  const n = usePlayback((s) => s.nSteps);
  const playing = usePlayback((s) => s.playing);
  const id = usePlayback((s) => s.episodeId);
  if (!id) return null;
  return (
    <section className="panel playback-panel" aria-label="playback" data-testid="playback-panel">
      <strong>episode {id.slice(0, 8)}</strong>
      <div className="buttons">
        <button type="button" onClick={playing ? pause : play} data-testid="btn-play">{playing ? 'pause' : 'play'}</button>
        <input type="range" min={0} max={Math.max(0, n - 1)} value={step} onChange={(e) => seek(Number(e.target.value))} aria-label="step" />
        <span className="num" data-testid="playback-step">{step + 1} / {n}</span>
      </div>
      <a href="/?desktop=1&task=valve">back to the live scene</a>
    </section>
  );
}
