import { connectionStore } from '../state/connectionStore';
import { poseStore } from '../state/poseStore';
import { SessionSocket } from './sessionSocket';

/** Wire a session socket to the stores. Returns the socket; call `stop()` to end it. */
export function connectSession(url: string): SessionSocket {
  const connection = connectionStore.getState();
  const socket = new SessionSocket(url, {
    onStatus: (status) => {
      connection.patch({ status });
      if (status === 'reconnecting') connectionStore.setState((s) => ({ reconnects: s.reconnects + 1 }));
    },
    onHello: ({ info }) => poseStore.getState().setBodies(info.bodies, info.rate_hz),
    onPoses: ({ seq, time, poses }) => poseStore.getState().setPoses(seq, time, poses),
    onLatency: (ms) => connection.patch({ latencyMs: ms }),
    onServerError: ({ code, message }) => connection.reportError(`server error ${code}: ${message}`),
    onProblem: (message) => connection.reportError(message),
  });
  socket.start();
  return socket;
}
