import { useFrame } from '@react-three/fiber';
import { useRef } from 'react';
import type { Object3D } from 'three';
import { POSE_FLOATS } from '../protocol/frames';
import { poseStore } from '../state/poseStore';
import { sceneStore } from '../state/sceneStore';

/**
 * Applies the latest POSES frame to the scene's body nodes, once per rendered frame. Reads the stores
 * transiently (no React re-render); body nodes are direct children of the Z-up root, so a world pose is
 * their local transform.
 */
export function BodyPoses() {
  const applied = useRef({ seq: -1, bodies: [] as string[], nodes: new Map<string, Object3D>() });
  const targets = useRef<(Object3D | null)[]>([]);

  useFrame(() => {
    const { bodies, poses, seq } = poseStore.getState();
    const { nodes } = sceneStore.getState();
    const last = applied.current;
    if (bodies !== last.bodies || nodes !== last.nodes) {
      targets.current = bodies.map((name) => nodes.get(name) ?? null);
      last.bodies = bodies;
      last.nodes = nodes;
      last.seq = -1;
    }
    if (seq === last.seq || seq < 0) return;
    last.seq = seq;
    const list = targets.current;
    for (let i = 0; i < list.length; i++) {
      const node = list[i];
      if (!node) continue;
      const o = i * POSE_FLOATS;
      node.position.set(poses[o], poses[o + 1], poses[o + 2]);
      // protocol (w, x, y, z) -> three (x, y, z, w)
      node.quaternion.set(poses[o + 4], poses[o + 5], poses[o + 6], poses[o + 3]);
    }
  });
  return null;
}
