/** REST control plane: sessions and scene assets (same origin as the page). */

export interface SessionInfo {
  id: string;
  scene_id: string;
  created_at: string;
  /** Path of the session's websocket, e.g. `/ws/sessions/<id>`. */
  websocket: string;
}

/** An HTTP error with the server's `detail` message. */
export class ApiError extends Error {
  readonly status: number;

  constructor(status: number, message: string) {
    super(message);
    this.name = 'ApiError';
    this.status = status;
  }
}

async function errorMessage(response: Response): Promise<string> {
  const text = await response.text();
  try {
    const body = JSON.parse(text) as { detail?: unknown };
    if (typeof body.detail === 'string') return body.detail;
    if (body.detail !== undefined) return JSON.stringify(body.detail);
  } catch {
    // not JSON: fall through
  }
  return text.trim() || `${response.status} ${response.statusText}`;
}

export async function createSession(sceneId: string, signal?: AbortSignal): Promise<SessionInfo> {
  const response = await fetch('/api/sessions', {
    method: 'POST',
    headers: { 'Content-Type': 'application/json', Accept: 'application/json' },
    body: JSON.stringify({ scene_id: sceneId }),
    signal,
  });
  if (!response.ok) throw new ApiError(response.status, await errorMessage(response));
  const session = (await response.json()) as SessionInfo;
  if (typeof session.websocket !== 'string' || typeof session.id !== 'string') {
    throw new ApiError(response.status, 'the session answer has no websocket path');
  }
  return session;
}

export function sceneGlbUrl(sceneId: string): string {
  return `/api/scenes/${encodeURIComponent(sceneId)}.glb`;
}

/** The websocket URL for a path on this page's origin (wss:// under https). */
export function websocketUrl(path: string, location: Location = window.location): string {
  const scheme = location.protocol === 'https:' ? 'wss:' : 'ws:';
  return `${scheme}//${location.host}${path}`;
}
