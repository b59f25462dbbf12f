import { backoffDelay } from '../net/backoff';

export type StreamStatus = 'connecting' | 'live' | 'reconnecting' | 'ended';
export const STREAM_EVENTS = ['round', 'budget', 'queue', 'decision', 'correction'] as const;
export type StreamEvent = (typeof STREAM_EVENTS)[number];

export interface RoundStreamHandlers {
  onEvent: (name: StreamEvent, data: unknown) => void;
  onStatus: (status: StreamStatus, reconnects: number) => void;
}

const BACKOFF = { baseMs: 500, maxMs: 10_000 };

/**
 * Follow a round's server-sent events (`GET /api/rounds/{id}/events`). A dropped stream is reopened with
 * backoff; the server sends the whole state on every connect, so a reconnect catches up. `end` (the round is
 * closed) stops it. Returns the function that stops it.
 */
export function openRoundStream(roundId: string, handlers: RoundStreamHandlers): () => void {
  let source: EventSource | null = null;
  let timer: ReturnType<typeof setTimeout> | null = null;
  let stopped = false;
  let attempt = 0;
  let reconnects = 0;
  const connect = () => {
    handlers.onStatus(reconnects === 0 ? 'connecting' : 'reconnecting', reconnects);
    const es = new EventSource(`/api/rounds/${encodeURIComponent(roundId)}/events`);
    source = es;
    const receive = (name: StreamEvent) => (event: MessageEvent<string>) => {
      if (attempt !== 0 || reconnects === 0) handlers.onStatus('live', reconnects);
      attempt = 0;
      handlers.onEvent(name, JSON.parse(event.data));
    };
    for (const name of STREAM_EVENTS) es.addEventListener(name, receive(name) as EventListener);
    es.onopen = () => handlers.onStatus('live', reconnects);
    es.addEventListener('end', () => {
      stopped = true;
      es.close();
      handlers.onStatus('ended', reconnects);
    });
    es.onerror = () => {
      es.close(); // EventSource would retry on its own, without backoff and without telling us
      if (stopped) return;
      reconnects += 1;
      handlers.onStatus('reconnecting', reconnects);
      timer = setTimeout(connect, backoffDelay(attempt++, BACKOFF));
    };
  };
  connect();
  return () => {
    stopped = true;
    if (timer !== null) clearTimeout(timer);
    source?.close();
  };
}
