import { dashboardStore, useDashboard, type RoundOut } from './dashboardStore';

const fmt = (v: number | null | undefined, digits = 0) => (v === null || v === undefined ? '∞' : v.toFixed(digits));

export function successRate(round: RoundOut): number | null {
  const { rollouts, failed } = round.counts;
  return rollouts > 0 ? (rollouts - failed) / rollouts : null;
}

/** Every round: state, rollouts, failures, snippets, corrections, budget used / left, operator time. */
export function RoundsTable() {
  const rounds = useDashboard((s) => s.rounds);
  const selected = useDashboard((s) => s.selectedId);
  return (
    <table data-testid="rounds-table">
      <thead>
        <tr>
          <th>task</th><th>round</th><th>method</th><th>state</th><th>rollouts</th><th>failed</th><th>success</th><th>snippets</th>
          <th>queued</th><th>corrections</th><th>samples</th><th>corrections left</th><th>operator time</th>
        </tr>
      </thead>
      <tbody>
        {rounds.map((r) => {
          const rate = successRate(r);
          return (
            <tr key={r.id} className={r.id === selected ? 'selected' : ''} data-testid={`round-row-${r.id}`} onClick={() => dashboardStore.setState({ selectedId: r.id })} style={{ cursor: 'pointer' }}>
              <td>{r.task}</td>
              <td>{r.index}</td>
              <td>{r.method}</td>
              <td data-testid="round-status">{r.status}</td>
              <td data-testid="round-rollouts">{r.counts.rollouts}</td>
              <td data-testid="round-failed">{r.counts.failed}</td>
              <td>{rate === null ? '-' : `${(rate * 100).toFixed(0)} %`}</td>
              <td data-testid="round-snippets">{r.counts.snippets}</td>
              <td>{r.counts.queued}</td>
              <td data-testid="round-corrections">{r.counts.corrections}</td>
              <td>{r.counts.samples}</td>
              <td data-testid="round-corrections-left">
                {fmt(r.budgets.corrections_per_round.used)} / {fmt(r.budgets.corrections_per_round.limit)} ({fmt(r.budgets.corrections_per_round.left)} left)
              </td>
              <td>{r.operator_time.total_s.toFixed(1)} s</td>
            </tr>
          );
        })}
      </tbody>
    </table>
  );
}
