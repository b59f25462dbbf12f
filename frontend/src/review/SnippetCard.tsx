import type { QueueItem } from './reviewStore';

type Snippet = QueueItem['snippets'][number];

/** One candidate moment: its 2D video (or why there is none yet), watch it in 3D, pick it. */
export function SnippetCard({ snippet, watching, disabled, onWatch, onPick }: {
  snippet: Snippet;
  watching: boolean;
  disabled: boolean;
  onWatch: () => void;
  onPick: () => void;
}) {
  return (
    <div className={`snippet${watching ? ' watching' : ''}`} data-testid={`snippet-${snippet.rank}`}>
      <strong>#{snippet.rank}</strong>{' '}
      <span className="muted num">steps {snippet.start_step}-{snippet.stop_step}, u {snippet.uncertainty_peak.toFixed(3)}</span>
      {snippet.video_url ? (
        <video src={snippet.video_url} muted loop autoPlay playsInline controls data-testid={`video-${snippet.rank}`} />
      ) : (
        <div className="media-pending" data-testid={`media-pending-${snippet.rank}`}>
          video not ready yet: the worker is still writing this snippet's media
        </div>
      )}
      <div className="buttons">
        <button type="button" onClick={onWatch} data-testid={`watch-${snippet.rank}`}>{watching ? 'watching in 3D' : 'watch in 3D'}</button>
        <button type="button" onClick={onPick} disabled={disabled} data-testid={`pick-${snippet.rank}`}>pick</button>
      </div>
    </div>
  );
}
