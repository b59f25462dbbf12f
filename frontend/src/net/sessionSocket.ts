import {
  decodeServerFrame,
  encodePing,
  FrameError,
  type ErrorFrame,
  type HelloFrame,
  type PosesFrame,
  type StateFrame,
} from '../protocol/frames';
import { backoffDelay } from './backoff';

export type SocketStatus = 'connecting' | 'connected' | 'reconnecting' | 'closed';

export interface SessionSocketHandlers {
  onStatus?: (status: SocketStatus) => void;
  onHello?: (frame: HelloFrame) => void;
  onPoses?: (frame: PosesFrame) => void;
  /** Session state after each control step: alignment, recording, mode, haptics. */
  onState?: (frame: StateFrame) => void;
  /** Round trip of a PING in milliseconds. */
  onLatency?: (ms: number) => void;
  /** An ERROR frame from the server (the session goes on). */
  onServerError?: (frame: ErrorFrame) => void;
  /** Something this side could not use: an undecodable frame, a close reason. */
  onProblem?: (message: string) => void;
}

export interface SessionSocketOptions {
  pingIntervalMs?: number;
  backoffBaseMs?: number;
  backoffMaxMs?: number;
  /** Injected for tests; the browser's WebSocket by default. */
  WebSocketImpl?: typeof WebSocket;
  now?: () => number;
}

/** Close codes after which reconnecting cannot help (4404: unknown session). */
const isFinalClose = (code: number) => code >= 4000 && code < 5000;

/**
 * One session's data-plane socket: decodes server frames, pings every second, and reconnects to the same
 * URL with exponential backoff when the socket drops. It knows nothing about React or the scene.
 */
export class SessionSocket {
  private socket: WebSocket | null = null;
  private pingTimer: ReturnType<typeof setInterval> | null = null;
  private retryTimer: ReturnType<typeof setTimeout> | null = null;
  private attempt = 0;
  private pingSeq = 0;
  private stopped = false;
  /** performance.now() of the last message from the server (stall detection). */
  lastMessageAt = 0;
  private readonly options: Required<SessionSocketOptions>;

  constructor(
    private readonly url: string,
    private readonly handlers: SessionSocketHandlers,
    options: SessionSocketOptions = {},
  ) {
    this.options = {
      pingIntervalMs: options.pingIntervalMs ?? 1000,
      backoffBaseMs: options.backoffBaseMs ?? 250,
      backoffMaxMs: options.backoffMaxMs ?? 5000,
      WebSocketImpl: options.WebSocketImpl ?? WebSocket,
      now: options.now ?? (() => performance.now() / 1000),
    };
  }

  start(): void {
    this.stopped = false;
    this.handlers.onStatus?.('connecting');
    this.open();
  }

  /** Close for good (no reconnect). */
  stop(): void {
    this.stopped = true;
    this.clearTimers();
    const socket = this.socket;
    this.socket = null;
    if (socket && socket.readyState <= 1) socket.close(1000, 'client closed');
  }

  private open(): void {
    const socket = new this.options.WebSocketImpl(this.url);
    socket.binaryType = 'arraybuffer';
    this.socket = socket;
    socket.onopen = () => {
      this.lastMessageAt = performance.now();
      this.startPinging(socket);
    };
    socket.onmessage = (event: MessageEvent) => this.receive(event.data);
    socket.onclose = (event: CloseEvent) => this.closed(socket, event);
    // Errors are followed by a close event, which decides what happens next.
    socket.onerror = () => undefined;
  }

  /** Send a frame if the socket is open; false (the frame is dropped) while it is (re)connecting. */
  send(bytes: Uint8Array): boolean {
    const socket = this.socket;
    if (!socket || socket.readyState !== 1) return false;
    socket.send(bytes);
    return true;
  }

  get isOpen(): boolean {
    return this.socket?.readyState === 1;
  }

  /** Drop the current socket and reconnect (a stalled stream: open but silent). */
  restart(reason = 'stream stalled'): void {
    const socket = this.socket;
    if (this.stopped || !socket) return;
    socket.onclose = null;
    socket.close(1000, reason);
    this.closed(socket, { code: 1006, reason } as CloseEvent);
  }

  private receive(data: unknown): void {
    this.lastMessageAt = performance.now();
    if (!(data instanceof ArrayBuffer)) {
      this.handlers.onProblem?.('the server sent a text message; only binary frames are expected');
      return;
    }
    let frame;
    try {
      frame = decodeServerFrame(data);
    } catch (err) {
      const message = err instanceof FrameError ? `${err.code}: ${err.message}` : String(err);
      this.handlers.onProblem?.(`undecodable frame (${message})`);
      return;
    }
    switch (frame.type) {
      case 'HELLO':
        this.attempt = 0;
        this.handlers.onHello?.(frame);
        this.handlers.onStatus?.('connected');
        break;
      case 'POSES':
        this.handlers.onPoses?.(frame);
        break;
      case 'STATE':
        this.handlers.onState?.(frame);
        break;
      case 'PONG':
        this.handlers.onLatency?.(Math.max(0, (this.options.now() - frame.echoed) * 1000));
        break;
      case 'ERROR':
        this.handlers.onServerError?.(frame);
        break;
    }
  }

  private startPinging(socket: WebSocket): void {
    this.stopPinging();
    const ping = () => {
      if (socket.readyState === 1) socket.send(encodePing(this.pingSeq++, this.options.now()));
    };
    ping();
    this.pingTimer = setInterval(ping, this.options.pingIntervalMs);
  }

  private closed(socket: WebSocket, event: CloseEvent): void {
    if (socket !== this.socket) return; // an old socket we already replaced or stopped
    this.socket = null;
    this.stopPinging();
    if (this.stopped) return;
    if (isFinalClose(event.code)) {
      this.handlers.onProblem?.(`session closed by the server (${event.code}${event.reason ? `: ${event.reason}` : ''})`);
      this.handlers.onStatus?.('closed');
      return;
    }
    const delay = backoffDelay(this.attempt++, {
      baseMs: this.options.backoffBaseMs,
      maxMs: this.options.backoffMaxMs,
    });
    this.handlers.onStatus?.('reconnecting');
    this.retryTimer = setTimeout(() => {
      this.retryTimer = null;
      if (!this.stopped) this.open();
    }, delay);
  }

  private stopPinging(): void {
    if (this.pingTimer !== null) clearInterval(this.pingTimer);
    this.pingTimer = null;
  }

  private clearTimers(): void {
    this.stopPinging();
    if (this.retryTimer !== null) clearTimeout(this.retryTimer);
    this.retryTimer = null;
  }
}
