import { useEffect, useMemo, useState } from 'react';
import type { AlignedData } from 'uplot';
import { api, unwrap, type Schemas } from '../api/client';
import { UplotChart } from './charts/UplotChart';

/** Training loss per epoch: the policy that collected the round, and its retraining once it runs. */
export function LossChart({ roundId, status }: { roundId: string; status: string }) {
  const [training, setTraining] = useState<Schemas['RoundTraining'] | null>(null);
  const [error, setError] = useState<string | null>(null);
  useEffect(() => {
    api.GET('/api/rounds/{round_id}/training', { params: { path: { round_id: roundId } } }).then(unwrap).then(setTraining, (err: unknown) => setError(String(err)));
  }, [roundId, status]);
  const { data, series } = useMemo(() => {
    const curves = [training?.collecting, training?.retraining];
    const n = Math.max(0, ...curves.map((c) => c?.loss.length ?? 0));
    const x = Array.from({ length: n }, (_, i) => i + 1);
    const lines: (number | null)[][] = [];
    const specs: { label: string; stroke: string }[] = [];
    curves.forEach((curve, i) => {
      if (!curve) return;
      lines.push(x.map((e) => curve.loss[e - 1] ?? null));
      specs.push({ label: i === 0 ? `collecting policy (${curve.checkpoint})` : `retraining (${curve.checkpoint})`, stroke: i === 0 ? '#2f6fde' : '#ff8c00' });
    });
    return { data: [x, ...lines] as AlignedData, series: specs };
  }, [training]);
  if (error) return <p className="error">{error}</p>;
  if (!training) return <p className="muted">loading the loss curves…</p>;
  if (series.length === 0) return <p className="muted">no training history in this round's checkpoints</p>;
  return <UplotChart title="training loss per epoch" data={data} series={series} xLabel="epoch" yLabel="loss" testId="chart-loss" />;
}
