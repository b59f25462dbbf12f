import { StrictMode } from 'react';
import { createRoot } from 'react-dom/client';
import { App } from './App';
import { AuthGate } from './auth/AuthGate';
import { installDebugHandle } from './debug/debugHandle';
import { startPlayback } from './desktop/playback';
import { pageRequest } from './session/params';
import { startSession } from './session/startSession';
import { connectionStore } from './state/connectionStore';
import './styles.css';

installDebugHandle();
const request = pageRequest(window.location.search);
if (request.kind === 'session') void startSession(request);
else if (request.kind === 'playback') void startPlayback(request.episodeId);
else {
  connectionStore.getState().patch({ status: 'failed' });
  connectionStore.getState().reportError(`this page address cannot be opened: ${request.message}`);
}

createRoot(document.getElementById('root')!).render(
  <StrictMode>
    <AuthGate>
      <App request={request} />
    </AuthGate>
  </StrictMode>,
);
