import { useState } from 'react';
import { App } from '../App';
import { startPlayback } from '../desktop/playback';
import { pageRequest, type PageRequest } from '../session/params';
import { startSession } from '../session/startSession';
import { connectionStore } from '../state/connectionStore';

let started: PageRequest | null = null;

/** Start what the address asks for once per page load: a re-render or StrictMode's double mount starts nothing twice. */
function begin(search: string): PageRequest {
  if (started) return started;
  const request = pageRequest(search);
  started = request;
  if (request.kind === 'session') void startSession(request);
  else if (request.kind === 'playback') void startPlayback(request.episodeId);
  else {
    connectionStore.getState().patch({ status: 'failed' });
    connectionStore.getState().reportError(`this page address cannot be opened: ${request.message}`);
  }
  return request;
}

/** The operator page (a chunk of its own: three.js and the scene load only for the views that show one). */
export default function OperatorView() {
  const [request] = useState(() => begin(window.location.search));
  return <App request={request} />;
}
