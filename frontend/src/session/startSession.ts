import { ApiError, createSession, websocketUrl } from '../api/sessions';
import { connectSession } from '../net/connectSession';
import type { SessionSocket } from '../net/sessionSocket';
import { connectionStore } from '../state/connectionStore';

/**
 * Create the page's session once and keep its socket connected. Runs outside React so that a re-render
 * (or StrictMode's double effects) never creates a second session.
 */
export async function startSession(sceneId: string): Promise<SessionSocket | null> {
  const connection = connectionStore.getState();
  connection.patch({ status: 'starting', sceneId });
  try {
    const session = await createSession(sceneId);
    connection.patch({
      status: 'connecting',
      sceneId: session.scene_id,
      sessionId: session.id,
      websocketPath: session.websocket,
    });
    return connectSession(websocketUrl(session.websocket));
  } catch (err) {
    const message =
      err instanceof ApiError
        ? `could not start a session for scene "${sceneId}": ${err.message} (HTTP ${err.status})`
        : `could not start a session for scene "${sceneId}": ${err instanceof Error ? err.message : String(err)}`;
    connection.patch({ status: 'failed' });
    connection.reportError(message);
    return null;
  }
}
