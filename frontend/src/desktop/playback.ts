import { createStore } from 'zustand/vanilla';
import { useStore } from 'zustand';
import { api, ApiError, unwrap, type PoseTrack } from '../api/client';
import { sceneGlbUrl, taskSceneId } from '../api/sessions';
import { connectionStore } from '../state/connectionStore';
import { poseStore } from '../state/poseStore';
import { sceneStore } from '../state/sceneStore';

/** What playback needs of a pose track: an episode's (`GET /api/episodes/{id}/poses`) or a review clip's. */
export type PlayableTrack = Pick<PoseTrack, 'bodies' | 'control_hz' | 'stride' | 'times' | 'poses'>;

/** Playback of a recorded episode (desktop mode) or of a review clip, from its pose track. */
export interface PlaybackState {
  episodeId: string | null;
  step: number;
  nSteps: number;
  playing: boolean;
  finishedLoops: number;
  /** Start again at the end (review clips loop until the reviewer decides). */
  loop: boolean;
  track: PlayableTrack | null;
}

export const playbackStore = createStore<PlaybackState>()(() => ({
  episodeId: null,
  step: 0,
  nSteps: 0,
  playing: false,
  finishedLoops: 0,
  loop: false,
  track: null,
}));

export function usePlayback<T>(selector: (state: PlaybackState) => T): T {
  return useStore(playbackStore, selector);
}

let timer: ReturnType<typeof setInterval> | null = null;

function show(step: number): void {
  const track = playbackStore.getState().track;
  if (!track || track.poses.length === 0) return;
  const index = Math.max(0, Math.min(track.poses.length - 1, step));
  poseStore.getState().setPoses(index, track.times[index] ?? 0, Float32Array.from(track.poses[index]));
  playbackStore.setState({ step: index });
}

export function play(): void {
  const { track } = playbackStore.getState();
  if (!track || timer !== null) return;
  playbackStore.setState({ playing: true });
  const period = (1000 / track.control_hz) * track.stride;
  let next = playbackStore.getState().step;
  if (next >= track.poses.length - 1) next = 0;
  const started = performance.now() - next * period;
  timer = setInterval(() => {
    // wall-clock paced: slow frames skip steps instead of slowing the episode down
    const step = Math.floor((performance.now() - started) / period);
    if (step >= track.poses.length) {
      show(track.poses.length - 1);
      pause();
      playbackStore.setState((s) => ({ finishedLoops: s.finishedLoops + 1 }));
      if (playbackStore.getState().loop) play();
      return;
    }
    show(step);
  }, Math.max(10, period / 2));
}

export function pause(): void {
  if (timer !== null) clearInterval(timer);
  timer = null;
  playbackStore.setState({ playing: false });
}

export function seek(step: number): void {
  pause();
  show(step);
}

/** Show a loaded track from its first step and play it (`loop`: again and again). */
export function playTrack(id: string, track: PlayableTrack, loop = false): void {
  pause();
  poseStore.getState().setBodies(track.bodies, track.control_hz);
  playbackStore.setState({ episodeId: id, track, nSteps: track.poses.length, step: 0, finishedLoops: 0, loop });
  show(0);
  play();
}

/** Load an episode's pose track and its scene, then play it. */
export async function startPlayback(episodeId: string): Promise<void> {
  const connection = connectionStore.getState();
  connection.patch({ status: 'starting', sceneId: `episode ${episodeId.slice(0, 8)}` });
  try {
    const track = unwrap(await api.GET('/api/episodes/{episode_id}/poses', { params: { path: { episode_id: episodeId } } }));
    const [task, embodiment] = track.scene_id.split('/');
    sceneStore.getState().setGlbUrl(sceneGlbUrl(taskSceneId(task, embodiment)));
    connection.patch({ status: 'connected', sessionId: `playback:${episodeId}`, sceneId: track.scene_id });
    playTrack(episodeId, track);
  } catch (err) {
    const message = err instanceof ApiError ? `${err.message} (HTTP ${err.status})` : err instanceof Error ? err.message : String(err);
    connection.patch({ status: 'failed' });
    connection.reportError(`could not play back episode ${episodeId}: ${message}`);
  }
}
