import type { Schemas } from '../api/client';
import type { PlayableTrack } from '../desktop/playback';

export type ClipPoses = Schemas['ClipPoses'];

/** A review clip's pose track (per step, per body: 7 floats) as the flat per-step rows playback shows. */
export function clipToTrack(clip: ClipPoses): PlayableTrack {
  return {
    bodies: clip.bodies,
    control_hz: clip.control_hz,
    stride: 1,
    times: clip.times,
    poses: clip.poses.map((bodies) => bodies.flat()),
  };
}
