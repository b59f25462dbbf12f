import type { SessionCreate } from '../api/client';

/** The scene a bare page address opens: the demo tabletop (a hand circling over a table; no task). */
const DEFAULT_SCENE_ID = 'tabletop';
const DIFFICULTIES = ['default', 'hard'];
const MODES = ['teleop', 'intervention', 'takeover'];

/** What the page URL asks for: a live session (plain scene or task), or playback of a recorded episode. */
export type PageRequest =
  | { kind: 'session'; body: SessionCreate; label: string; forceDesktop: boolean }
  | { kind: 'playback'; episodeId: string; forceDesktop: true }
  | { kind: 'invalid'; message: string };

/**
 * `?scene=<id>` | `?task=valve&embodiment=xhand_right&difficulty=default&mode=teleop&seed=0&time_limit=60`
 * (`mode=takeover&episode=<id>&step=<n>`; `mode=intervention&checkpoint=<path under DATA_DIR>` lets a trained
 * policy drive) | `?playback=<episode id>`; `&desktop=1` forces desktop mode.
 * Values the server also checks (task, embodiment) go to it; malformed numbers and unknown enums are caught here.
 */
export function pageRequest(search: string): PageRequest {
  const q = new URLSearchParams(search);
  const get = (name: string) => q.get(name)?.trim() || null;
  const forceDesktop = ['1', 'true', 'yes'].includes(get('desktop') ?? '');
  const playback = get('playback');
  if (playback) {
    if (!/^[0-9a-f]{32}$/.test(playback)) return { kind: 'invalid', message: `"${playback}" is not an episode id (32 hex digits)` };
    return { kind: 'playback', episodeId: playback, forceDesktop: true };
  }
  const task = get('task');
  if (!task) {
    const scene = get('scene') ?? DEFAULT_SCENE_ID;
    return { kind: 'session', body: { scene_id: scene } as SessionCreate, label: scene, forceDesktop };
  }
  const difficulty = get('difficulty') ?? 'default';
  if (!DIFFICULTIES.includes(difficulty)) return { kind: 'invalid', message: `unknown difficulty "${difficulty}"; known: ${DIFFICULTIES.join(', ')}` };
  const mode = get('mode') ?? 'teleop';
  if (!MODES.includes(mode)) return { kind: 'invalid', message: `unknown mode "${mode}"; known: ${MODES.join(', ')}` };
  const body: Record<string, unknown> = { task, embodiment: get('embodiment') ?? 'xhand_right', difficulty, mode };
  for (const [name, key, integer] of [['seed', 'seed', true], ['time_limit', 'time_limit', false], ['step', 'step', true], ['tau', 'tau', false]] as const) {
    const raw = get(name);
    if (raw === null) continue;
    const value = Number(raw);
    if (!Number.isFinite(value) || value < 0 || (integer && !Number.isInteger(value))) {
      return { kind: 'invalid', message: `"${name}=${raw}" is not a valid ${integer ? 'non-negative integer' : 'number'}` };
    }
    body[key] = value;
  }
  const episode = get('episode');
  if (episode) body.episode_id = episode;
  const checkpoint = get('checkpoint');
  if (checkpoint) {
    if (mode !== 'intervention') return { kind: 'invalid', message: 'checkpoint=<path> drives only mode=intervention' };
    body.checkpoint = checkpoint;
  }
  if (mode === 'takeover' && (!episode || body.step === undefined)) {
    return { kind: 'invalid', message: 'takeover mode needs episode=<id> and step=<n> (the recorded state to take over from)' };
  }
  return { kind: 'session', body: body as SessionCreate, label: task, forceDesktop };
}
