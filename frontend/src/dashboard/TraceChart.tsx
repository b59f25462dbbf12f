import { useEffect, useMemo, useState } from 'react';
import type { AlignedData } from 'uplot';
import { api, ApiError, unwrap, type Schemas } from '../api/client';
import { UplotChart, type Band } from './charts/UplotChart';
import { useDashboard } from './dashboardStore';

/**
 * A failed rollout's uncertainty trace u_t with its snippets' windows; the window the reviewer picked (it holds
 * the decision's takeover step, a lead before its peak) is drawn darker.
 */
export function TraceChart({ roundId }: { roundId: string }) {
  const [episodes, setEpisodes] = useState<string[]>([]);
  const [episode, setEpisode] = useState<string | null>(null);
  const [trace, setTrace] = useState<Schemas['UncertaintyTrace'] | null>(null);
  const [note, setNote] = useState<string | null>(null);
  const decision = useDashboard((s) => (episode ? s.decisions[episode] : undefined));
  const queue = useDashboard((s) => s.queue);

  useEffect(() => {
    api
      .GET('/api/episodes', { params: { query: { round_id: [roundId], kind: ['rollout'], success: false, order: 'oldest', limit: 100 } } })
      .then(unwrap)
      .then((list) => {
        const ids = list.items.map((e) => e.id);
        setEpisodes(ids);
        setEpisode((current) => current ?? ids[0] ?? null);
      }, (err: unknown) => setNote(String(err)));
  }, [roundId, queue.length]);

  useEffect(() => {
    if (!episode) return;
    let live = true;
    setTrace(null);
    api.GET('/api/episodes/{episode_id}/uncertainty', { params: { path: { episode_id: episode } } }).then(unwrap).then(
      (t) => {
        if (!live) return;
        setTrace(t);
        setNote(null);
      },
      (err: unknown) => live && setNote(err instanceof ApiError && err.status === 404 ? 'not scored yet' : String(err)),
    );
    return () => {
      live = false;
    };
  }, [episode, queue]);

  const { data, bands, picked } = useMemo(() => {
    const values = trace?.trace ?? [];
    const pickedStep = decision?.takeover_step ?? null;
    const windows = (trace?.windows ?? []) as number[][];
    const peaks = ((trace?.peaks ?? []) as { step: number }[]).map((p) => p.step);
    // a pick takes over a lead (< half a window) before its peak, and peaks are a window apart: the picked
    // window is the one whose peak is the first at or after the takeover step
    const after = peaks.filter((p) => pickedStep !== null && p >= pickedStep);
    const pickedPeak = decision?.decision === 'picked' && after.length > 0 ? Math.min(...after) : null;
    const shaded: Band[] = windows.map(([from, to], i) => ({
      from,
      to,
      color: peaks[i] === pickedPeak ? 'rgba(255,140,0,0.4)' : 'rgba(47,111,222,0.14)',
    }));
    return { data: [values.map((_, t) => t), values] as AlignedData, bands: shaded, picked: pickedPeak };
  }, [trace, decision]);

  return (
    <div data-testid="trace-panel">
      <label>
        rollout{' '}
        <select value={episode ?? ''} onChange={(e) => setEpisode(e.target.value)} data-testid="trace-episode">
          {episodes.map((id) => <option key={id} value={id}>{id.slice(0, 8)}</option>)}
        </select>
      </label>{' '}
      {decision && <span className="muted" data-testid="trace-decision">{decision.decision}{decision.takeover_step !== null ? ` at step ${decision.takeover_step}` : ''}{picked !== null ? `, the window of the peak at step ${picked} (orange)` : ''}</span>}
      {note && <span className="muted"> {note}</span>}
      {trace && (
        <UplotChart title="uncertainty u_t (MC dropout) and the snippets' windows" data={data} bands={bands}
          series={[{ label: 'u_t', stroke: '#d64545' }]} xLabel="step" yLabel="u" testId="chart-trace" />
      )}
    </div>
  );
}
