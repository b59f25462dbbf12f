/** REST control plane: sessions and scene assets (same origin as the page), through the typed client. */
import { api, ApiError, unwrap, type SessionCreate, type SessionOut } from './client';

export { ApiError };
export type SessionInfo = SessionOut;

export async function createSession(body: SessionCreate | string, signal?: AbortSignal): Promise<SessionInfo> {
  const request: SessionCreate = typeof body === 'string' ? ({ scene_id: body } as SessionCreate) : body;
  const session = unwrap(await api.POST('/api/sessions', { body: request, signal }));
  if (typeof session.websocket !== 'string' || typeof session.id !== 'string') {
    throw new ApiError(500, 'the session answer has no websocket path');
  }
  return session;
}

export function sceneGlbUrl(sceneId: string): string {
  return `/api/scenes/${encodeURIComponent(sceneId)}.glb`;
}

/** The GLB scene of a task with an embodiment (the registry names non-default hands `<task>-gripper`). */
export function taskSceneId(task: string, embodiment: string | null | undefined): string {
  return !embodiment || embodiment === 'xhand_right' ? task : `${task}-gripper`;
}

/** The websocket URL for a path on this page's origin (wss:// under https). */
export function websocketUrl(path: string, location: Location = window.location): string {
  const scheme = location.protocol === 'https:' ? 'wss:' : 'ws:';
  return `${scheme}//${location.host}${path}`;
}
