import { useEffect, useState } from 'react';
import { api, ApiError, unwrap } from '../api/client';
import { applyEvent, type RoundOut } from './dashboardStore';

const FIELDS = [
  ['corrections_per_round', 'corrections per round'],
  ['reviews_per_batch', 'reviews per batch'],
  ['retrain_after_samples', 'retrain after samples'],
  ['operator_time_s', 'operator time (s, empty: no limit)'],
] as const;
type Field = (typeof FIELDS)[number][0];

function limits(round: RoundOut): Record<Field, string> {
  const b = round.budgets;
  return {
    corrections_per_round: String(b.corrections_per_round.limit ?? ''),
    reviews_per_batch: String(b.reviews_per_batch),
    retrain_after_samples: String(b.retrain_after_samples.limit ?? ''),
    operator_time_s: b.operator_time_s.limit === null ? '' : String(b.operator_time_s.limit),
  };
}

/** New limits for an open round (PATCH .../budgets); the server's refusal is shown with its reason. */
export function BudgetEditor({ round }: { round: RoundOut }) {
  const [values, setValues] = useState(() => limits(round));
  const [result, setResult] = useState<{ ok: boolean; text: string } | null>(null);
  useEffect(() => setValues(limits(round)), [round.id]); // eslint-disable-line react-hooks/exhaustive-deps
  const save = async () => {
    const body: Record<string, number | null> = {};
    for (const [field] of FIELDS) {
      const raw = values[field].trim();
      if (raw === limits(round)[field]) continue;
      body[field] = raw === '' ? null : Number(raw);
    }
    try {
      const out = unwrap(await api.PATCH('/api/rounds/{round_id}/budgets', { params: { path: { round_id: round.id } }, body }));
      applyEvent('round', out);
      setResult({ ok: true, text: `saved: ${Object.keys(body).join(', ') || 'nothing changed'}` });
    } catch (err) {
      setResult({ ok: false, text: `refused: ${err instanceof ApiError ? `${err.message} (HTTP ${err.status})` : String(err)}` });
    }
  };
  return (
    <form
      data-testid="budget-editor"
      onSubmit={(e) => {
        e.preventDefault();
        void save();
      }}
    >
      {FIELDS.map(([field, label]) => (
        <label key={field} style={{ display: 'block' }}>
          {label}{' '}
          <input value={values[field]} onChange={(e) => setValues({ ...values, [field]: e.target.value })} size={8} data-testid={`budget-${field}`} />
        </label>
      ))}
      <button type="submit" disabled={round.status !== 'open'} data-testid="budget-save">save budgets</button>
      {round.status !== 'open' && <span className="muted"> the round is {round.status}: its budgets are final</span>}
      {result && <p className={result.ok ? 'muted' : 'refusal'} data-testid="budget-result">{result.text}</p>}
    </form>
  );
}
