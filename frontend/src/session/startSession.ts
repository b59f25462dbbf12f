import { ApiError, createSession, sceneGlbUrl, taskSceneId, websocketUrl } from '../api/sessions';
import { connectSession } from '../net/connectSession';
import type { SessionSocket } from '../net/sessionSocket';
import { connectionStore } from '../state/connectionStore';
import { sceneStore } from '../state/sceneStore';
import type { PageRequest } from './params';

/**
 * Create the page's session once and keep its socket connected. Runs outside React so that a re-render
 * (or StrictMode's double effects) never creates a second session.
 */
export async function startSession(request: Extract<PageRequest, { kind: 'session' }>): Promise<SessionSocket | null> {
  const connection = connectionStore.getState();
  connection.patch({ status: 'starting', sceneId: request.label });
  try {
    const session = await createSession(request.body);
    const task = request.body.task;
    const glbScene = task ? taskSceneId(task, request.body.embodiment) : session.scene_id;
    sceneStore.getState().setGlbUrl(sceneGlbUrl(glbScene));
    connection.patch({
      status: 'connecting',
      sceneId: session.scene_id,
      sessionId: session.id,
      websocketPath: session.websocket,
    });
    return connectSession(websocketUrl(session.websocket));
  } catch (err) {
    const what = request.body.task ? `task "${request.body.task}" (${request.body.embodiment})` : `scene "${request.label}"`;
    const message =
      err instanceof ApiError
        ? `could not start a session for ${what}: ${err.message} (HTTP ${err.status})`
        : `could not start a session for ${what}: ${err instanceof Error ? err.message : String(err)}`;
    connection.patch({ status: 'failed' });
    connection.reportError(message);
    return null;
  }
}
