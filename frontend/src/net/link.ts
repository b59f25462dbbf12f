import { encodeControl, type CommandValue } from '../protocol/frames';
import type { SessionSocket } from './sessionSocket';

/** The page's live session socket (one per page), for the parts that send: hand streamers, panels. */
let active: SessionSocket | null = null;
let controlSeq = 0;

export function setActiveSocket(socket: SessionSocket | null): void {
  active = socket;
}

export function activeSocket(): SessionSocket | null {
  return active;
}

/** Send a CONTROL command (record, pause, reset, discard, take over, hand back); false if not connected. */
export function sendControl(command: CommandValue, argument = 0): boolean {
  return active?.send(encodeControl(controlSeq++, performance.now() / 1000, command, argument)) ?? false;
}
