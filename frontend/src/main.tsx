import { StrictMode } from 'react';
import { createRoot } from 'react-dom/client';
import { App } from './App';
import { installDebugHandle } from './debug/debugHandle';
import { sceneIdFromSearch } from './session/sceneId';
import { startSession } from './session/startSession';
import './styles.css';

installDebugHandle();
void startSession(sceneIdFromSearch(window.location.search));

createRoot(document.getElementById('root')!).render(
  <StrictMode>
    <App />
  </StrictMode>,
);
