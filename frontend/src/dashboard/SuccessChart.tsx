import { useMemo } from 'react';
import type { AlignedData } from 'uplot';
import type { Schemas } from '../api/client';
import { UplotChart } from './charts/UplotChart';
import type { RoundOut } from './dashboardStore';
import { successRate } from './RoundsTable';

const COLORS: Record<string, string> = { default: '#2f6fde', hard: '#8b5cf6' };

/**
 * Success rate per round: of the round's own rollouts (Default, as collected) and, where the round's policy was
 * evaluated, per difficulty.
 */
export function SuccessChart({ rounds, table }: { rounds: RoundOut[]; table: Schemas['EvaluationTable'] | null }) {
  const { data, series } = useMemo(() => {
    const ordered = [...rounds].sort((a, b) => a.index - b.index);
    const x = ordered.map((r) => r.index);
    const rollouts = ordered.map((r) => {
      const rate = successRate(r);
      return rate === null ? null : rate * 100;
    });
    const lines: (number | null)[][] = [rollouts];
    const specs = [{ label: 'rollouts (default)', stroke: '#1f9d55', points: { show: true } }];
    for (const difficulty of table?.difficulties ?? []) {
      const byRound = new Map((table?.rows ?? []).filter((row) => row.method === ordered[0]?.method).map((row) => [row.round_index, row.success[difficulty]]));
      if (![...byRound.values()].some((v) => v !== undefined)) continue;
      lines.push(x.map((i) => (byRound.get(i) === undefined ? null : byRound.get(i)! * 100)));
      specs.push({ label: `evaluation (${difficulty})`, stroke: COLORS[difficulty] ?? '#6b7280', points: { show: true } });
    }
    return { data: [x, ...lines] as AlignedData, series: specs };
  }, [rounds, table]);
  return <UplotChart title="success rate per round (%)" data={data} series={series} xLabel="round" yLabel="%" testId="chart-success" />;
}
