import { useEffect, useState } from 'react';
import { api, unwrap, type Schemas } from '../api/client';

/**
 * Why the moments were flagged: the rollout's MC-dropout trace u_t as a line, each snippet's window shaded
 * (the one playing darker). Plain SVG: the review page loads no chart library.
 */
export function UncertaintyStrip({ url, episodeId, windows, watching }: {
  url: string | null;
  episodeId: string;
  windows: { id: string; start: number; stop: number }[];
  watching: string | null;
}) {
  const [trace, setTrace] = useState<number[] | null>(null);
  useEffect(() => {
    let live = true;
    setTrace(null);
    if (url) {
      api.GET('/api/episodes/{episode_id}/uncertainty', { params: { path: { episode_id: episodeId } } }).then(unwrap).then(
        (t) => live && setTrace((t as Schemas['UncertaintyTrace']).trace),
        () => live && setTrace(null),
      );
    }
    return () => {
      live = false;
    };
  }, [url, episodeId]);
  if (!trace || trace.length < 2) return null;
  const max = Math.max(...trace) || 1;
  const n = trace.length;
  const points = trace.map((u, t) => `${(t / (n - 1)) * 100},${40 - (u / max) * 36}`).join(' ');
  return (
    <svg className="trace-strip" viewBox="0 0 100 40" preserveAspectRatio="none" data-testid="uncertainty-strip" aria-label="uncertainty trace">
      {windows.map((w) => (
        <rect key={w.id} x={(w.start / n) * 100} width={((w.stop - w.start) / n) * 100} y={0} height={40}
          fill={w.id === watching ? 'rgba(47,111,222,0.35)' : 'rgba(47,111,222,0.12)'} />
      ))}
      <polyline points={points} fill="none" stroke="#d64545" strokeWidth={0.8} vectorEffect="non-scaling-stroke" />
    </svg>
  );
}
