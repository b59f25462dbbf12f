import { createStore } from 'zustand/vanilla';
import { useStore } from 'zustand';
import type { Schemas } from '../api/client';
import type { StreamEvent, StreamStatus } from './roundStream';

export type RoundOut = Schemas['RoundOut'];
export type DecisionOut = Schemas['DecisionOut'];
/** Event `correction` (api/schemas/rounds.py CorrectionOut; only the event stream carries it). */
export interface CorrectionOut {
  episode_id: string;
  parent_episode_id: string | null;
  kind: string;
  status: string;
  discarded: boolean;
  takeover_step: number | null;
  n_steps: number;
}

/** The dashboard's live picture: the rounds, and the selected round as its event stream tells it. */
export interface DashboardState {
  rounds: RoundOut[];
  selectedId: string | null;
  stream: StreamStatus | null;
  reconnects: number;
  /** Events received from the stream (all connections): the page shows it moves. */
  events: number;
  queue: { episode_id: string; ready: boolean }[];
  decisions: Record<string, DecisionOut>;
  corrections: Record<string, CorrectionOut>;
  error: string | null;
}

export const dashboardStore = createStore<DashboardState>()(() => ({
  rounds: [],
  selectedId: null,
  stream: null,
  reconnects: 0,
  events: 0,
  queue: [],
  decisions: {},
  corrections: {},
  error: null,
}));

export function useDashboard<T>(selector: (state: DashboardState) => T): T {
  return useStore(dashboardStore, selector);
}

/** One event of the selected round's stream into the picture (the round's row in the table follows it). */
export function applyEvent(name: StreamEvent, data: unknown): void {
  dashboardStore.setState((s) => {
    const events = s.events + 1;
    switch (name) {
      case 'round': {
        const round = data as RoundOut;
        const known = s.rounds.some((r) => r.id === round.id);
        return { events, rounds: known ? s.rounds.map((r) => (r.id === round.id ? round : r)) : [round, ...s.rounds] };
      }
      case 'budget': {
        const budgets = data as RoundOut['budgets'];
        return { events, rounds: s.rounds.map((r) => (r.id === s.selectedId ? { ...r, budgets } : r)) };
      }
      case 'queue':
        return { events, queue: (data as { items: DashboardState['queue'] }).items };
      case 'decision': {
        const decision = data as DecisionOut;
        return { events, decisions: { ...s.decisions, [decision.episode_id]: decision } };
      }
      case 'correction': {
        const correction = data as CorrectionOut;
        return { events, corrections: { ...s.corrections, [correction.episode_id]: correction } };
      }
    }
  });
}
