import { beforeEach, describe, expect, it } from 'vitest';
import { applyEvent, dashboardStore, type RoundOut } from './dashboardStore';

const round = (id: string, rollouts: number) => ({ id, index: 1, counts: { rollouts }, budgets: { spent: [] } }) as unknown as RoundOut;

describe('applyEvent', () => {
  beforeEach(() => dashboardStore.setState({ rounds: [round('a', 0), round('b', 5)], selectedId: 'a', events: 0, queue: [], decisions: {}, corrections: {} }));

  it('a round event replaces its row, or adds a new round on top', () => {
    applyEvent('round', round('a', 4));
    expect(dashboardStore.getState().rounds.map((r) => [r.id, r.counts.rollouts])).toEqual([['a', 4], ['b', 5]]);
    applyEvent('round', round('c', 1));
    expect(dashboardStore.getState().rounds.map((r) => r.id)).toEqual(['c', 'a', 'b']);
    expect(dashboardStore.getState().events).toBe(2);
  });

  it('a budget event goes to the selected round only', () => {
    const budgets = { spent: ['operator_time_s'] } as unknown as RoundOut['budgets'];
    applyEvent('budget', budgets);
    const [a, b] = dashboardStore.getState().rounds;
    expect(a.budgets.spent).toEqual(['operator_time_s']);
    expect(b.budgets.spent).toEqual([]);
  });

  it('queue, decision and correction events keep the latest per rollout', () => {
    applyEvent('queue', { round_id: 'a', items: [{ episode_id: 'e1', ready: false }] });
    applyEvent('decision', { episode_id: 'e1', decision: 'rejected' });
    applyEvent('decision', { episode_id: 'e1', decision: 'picked' });
    applyEvent('correction', { episode_id: 'c1', status: 'recording' });
    const s = dashboardStore.getState();
    expect(s.queue).toEqual([{ episode_id: 'e1', ready: false }]);
    expect(s.decisions.e1.decision).toBe('picked');
    expect(s.corrections.c1.status).toBe('recording');
  });
});
