import type { Schemas } from '../api/client';

/** Table I's shape: each method's policy after each round, its success rate per difficulty. */
export function EvaluationTableView({ table }: { table: Schemas['EvaluationTable'] | null }) {
  if (!table) return null;
  if (table.rows.length === 0) return <p className="muted" data-testid="evaluation-table">no evaluation of {table.task}'s round policies yet (`vrdagger evaluate`)</p>;
  return (
    <table data-testid="evaluation-table">
      <thead>
        <tr><th>method</th><th>round</th><th>policy</th>{table.difficulties.map((d) => <th key={d}>{d}</th>)}</tr>
      </thead>
      <tbody>
        {table.rows.map((row) => (
          <tr key={`${row.method}-${row.round_id}`}>
            <td>{row.method}</td><td>{row.round_index}</td><td className="muted">{row.checkpoint ?? '-'}</td>
            {table.difficulties.map((d) => (
              <td key={d}>{row.success[d] === undefined ? '-' : `${(row.success[d] * 100).toFixed(0)} % (n ${row.episodes[d]})`}</td>
            ))}
          </tr>
        ))}
      </tbody>
    </table>
  );
}
