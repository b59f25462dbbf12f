import { useEffect, useState } from 'react';
import { api, detailMessage, unwrap, type EpisodeSummary } from '../api/client';
import { authFetch } from '../auth/authFetch';

const KINDS = ['demo', 'rollout', 'correction', 'hil_correction', 'intervention'] as const;
type Kind = (typeof KINDS)[number];

/** The dataset: episodes by kind (and round), each playable; an export of the selection downloads as an archive. */
export function DatasetBrowser({ roundId, refresh }: { roundId: string | null; refresh: number }) {
  const [kind, setKind] = useState<Kind | ''>('');
  const [onlyRound, setOnlyRound] = useState(false);
  const [items, setItems] = useState<EpisodeSummary[] | null>(null);
  const [formats, setFormats] = useState<Record<string, string>>({});
  const [format, setFormat] = useState('');
  const [exportState, setExportState] = useState<string | null>(null);
  const [download, setDownload] = useState<{ url: string; name: string } | null>(null);
  const filter = { ...(kind ? { kind: [kind] } : {}), ...(onlyRound && roundId ? { round_id: [roundId] } : {}) };

  useEffect(() => {
    api.GET('/api/exports/formats').then(unwrap).then((f) => {
      setFormats(f);
      setFormat((current) => current || Object.keys(f)[0] || '');
    }, () => undefined);
  }, []);
  useEffect(() => {
    api.GET('/api/episodes', { params: { query: { ...filter, order: 'newest', limit: 25 } } }).then(unwrap).then((l) => setItems(l.items), () => setItems([]));
  }, [kind, onlyRound, roundId, refresh]); // eslint-disable-line react-hooks/exhaustive-deps

  const exportSelection = async () => {
    setExportState('exporting…');
    setDownload(null);
    // the archive streams back: fetched here (with the CSRF header) so a refusal (nothing selected, a bad filter,
    // a role without exports) is shown, not downloaded
    const response = await authFetch('/api/exports', { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify({ format, filter, name: 'dataset' }) });
    if (!response.ok) {
      setExportState(`export refused: ${detailMessage(await response.json().catch(() => undefined), response)} (HTTP ${response.status})`);
      return;
    }
    const blob = await response.blob();
    const name = /filename="?([^";]+)/.exec(response.headers.get('content-disposition') ?? '')?.[1] ?? `dataset-${format}`;
    setDownload({ url: URL.createObjectURL(blob), name });
    setExportState(`${(blob.size / 1024).toFixed(0)} KB`);
  };

  return (
    <div data-testid="dataset-browser">
      <label>
        kind{' '}
        <select value={kind} onChange={(e) => setKind(e.target.value as Kind | '')} data-testid="dataset-kind">
          <option value="">all</option>
          {KINDS.map((k) => <option key={k}>{k}</option>)}
        </select>
      </label>{' '}
      <label>
        <input type="checkbox" checked={onlyRound} onChange={(e) => setOnlyRound(e.target.checked)} disabled={!roundId} /> selected round only
      </label>{' '}
      <select value={format} onChange={(e) => setFormat(e.target.value)} data-testid="export-format">
        {Object.entries(formats).map(([id, label]) => <option key={id} value={id} title={label}>{id}</option>)}
      </select>{' '}
      <button type="button" onClick={() => void exportSelection()} disabled={!format} data-testid="export">export</button>{' '}
      {exportState && <span className="muted" data-testid="export-state">{exportState}</span>}{' '}
      {download && <a href={download.url} download={download.name} data-testid="export-download">download {download.name}</a>}
      <table>
        <thead><tr><th>episode</th><th>kind</th><th>task</th><th>round</th><th>steps</th><th>result</th><th></th></tr></thead>
        <tbody>
          {items?.map((e) => (
            <tr key={e.id} data-testid={`dataset-episode-${e.id}`}>
              <td className="num">{e.id.slice(0, 8)}</td><td>{e.kind}</td><td>{e.task_id ?? '-'}</td><td>{e.round_id?.slice(0, 8) ?? '-'}</td>
              <td>{e.n_steps}</td><td>{e.success === null ? '-' : e.success ? 'success' : 'failure'}{e.discarded ? ' (discarded)' : ''}</td>
              <td><a href={`/?playback=${e.id}`}>play back</a></td>
            </tr>
          ))}
        </tbody>
      </table>
    </div>
  );
}
