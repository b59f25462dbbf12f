import { usePlayback } from '../desktop/playback';
import { decide, scrub, togglePlay } from './reviewFlow';
import { useReview, type QueueItem } from './reviewStore';

/** HIL: the whole rollout (video and 3D), a scrubber over its steps, take over at the step scrubbed to. */
export function HilScrubber({ item, disabled }: { item: QueueItem; disabled: boolean }) {
  const step = useReview((s) => s.scrubStep);
  const playing = usePlayback((s) => s.playing && s.episodeId === 'rollout');
  const shown = usePlayback((s) => (s.episodeId === 'rollout' ? s.step : null));
  const media = item.rollout;
  const seconds = step / item.control_hz;
  return (
    <div data-testid="hil-scrubber">
      {media?.video_url ? (
        <video
          src={media.video_url}
          muted
          playsInline
          className="hil-video"
          style={{ width: '100%', maxHeight: 220, background: '#1d232b' }}
          ref={(video) => {
            if (video && Math.abs(video.currentTime - seconds) > 0.05) video.currentTime = seconds;
          }}
          data-testid="hil-video"
        />
      ) : (
        <div className="media-pending" data-testid="media-pending-rollout">video not ready yet: the worker is still writing this rollout's media</div>
      )}
      <div className="buttons">
        <button type="button" onClick={togglePlay} data-testid="hil-play">{playing ? 'pause' : 'play'}</button>
        <input
          type="range"
          min={0}
          max={Math.max(0, item.n_steps - 1)}
          value={shown ?? step}
          onChange={(e) => scrub(Number(e.target.value))}
          aria-label="takeover step"
          data-testid="scrubber"
          style={{ flex: 1 }}
        />
        <span className="num" data-testid="scrub-step">step {shown ?? step} / {item.n_steps}</span>
      </div>
      <div className="buttons">
        <button type="button" onClick={() => void decide('picked', { step: shown ?? step })} disabled={disabled} data-testid="take-over-here">
          take over here
        </button>
        <button type="button" onClick={() => void decide('rejected')} disabled={disabled} data-testid="reject-all">reject</button>
      </div>
    </div>
  );
}
