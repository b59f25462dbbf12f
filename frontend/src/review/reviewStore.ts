import { createStore } from 'zustand/vanilla';
import { useStore } from 'zustand';
import type { Schemas } from '../api/client';

export type QueueItem = Schemas['QueueItem'];
export type RoundOut = Schemas['RoundOut'];

/** Where the reviewer stands: which rollout is shown, what plays, a refusal, the takeover in progress. */
export interface ReviewState {
  roundId: string | null;
  round: RoundOut | null;
  /** The rollouts offered now (GET .../queue), oldest first. */
  items: QueueItem[];
  loadError: string | null;
  /** The rollout under review (the first offered one this page has not decided). */
  current: QueueItem | null;
  /** performance.now() when the current rollout was first shown with its media: review_s counts from here. */
  shownAt: number | null;
  /** The snippet (its id) or 'rollout' (HIL) whose pose track plays in the scene. */
  watching: string | null;
  /** Why the 3D replay cannot play (its pose track is not written yet, ...). */
  clipMessage: string | null;
  /** HIL: the step the reviewer scrubbed to. */
  scrubStep: number;
  /** A decision the server refused, with its reason. */
  refusal: string | null;
  deciding: boolean;
  /** A pick's takeover: the live session restored to the recorded state. */
  takeover: { episodeId: string; sessionId: string; step: number | null } | null;
  /** Corrections recorded from this page, newest last. */
  corrected: { episodeId: string; steps: number }[];
  /** Rollouts decided from this page (the queue may still list one until the server recounts). */
  decided: string[];
}

export const INITIAL_REVIEW: Omit<ReviewState, 'roundId'> = {
  round: null,
  items: [],
  loadError: null,
  current: null,
  shownAt: null,
  watching: null,
  clipMessage: null,
  scrubStep: 0,
  refusal: null,
  deciding: false,
  takeover: null,
  corrected: [],
  decided: [],
};

export const reviewStore = createStore<ReviewState>()(() => ({ roundId: null, ...INITIAL_REVIEW }));

export function useReview<T>(selector: (state: ReviewState) => T): T {
  return useStore(reviewStore, selector);
}
