import { useEffect, useState } from 'react';
import { api, unwrap, type Schemas } from '../api/client';

/** What an operator hour buys: seconds per kept sample and where they went, per method (rejections included). */
export function CollectionTimesTable({ task, refresh }: { task: string; refresh: number }) {
  const [times, setTimes] = useState<Schemas['CollectionTimes'] | null>(null);
  useEffect(() => {
    api.GET('/api/collection-times', { params: { query: { task } } }).then(unwrap).then(setTimes, () => setTimes(null));
  }, [task, refresh]);
  if (!times) return null;
  if (times.methods.length === 0) return <p className="muted" data-testid="collection-times">no operator time recorded for {task} yet</p>;
  return (
    <table data-testid="collection-times">
      <thead>
        <tr><th>method</th><th>samples</th><th>reviews</th><th>review s</th><th>alignment s</th><th>correction s</th><th>total s</th><th>s / sample</th></tr>
      </thead>
      <tbody>
        {times.methods.map((m) => (
          <tr key={m.method}>
            <td>{m.method}</td><td>{m.samples}</td><td>{m.reviews}</td><td>{m.review_s.toFixed(1)}</td><td>{m.alignment_s.toFixed(1)}</td>
            <td>{m.correction_s.toFixed(1)}</td><td>{m.total_s.toFixed(1)}</td><td>{m.seconds_per_sample === null ? '-' : m.seconds_per_sample.toFixed(1)}</td>
          </tr>
        ))}
      </tbody>
    </table>
  );
}
