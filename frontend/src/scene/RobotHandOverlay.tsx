import { useFrame } from '@react-three/fiber';
import { useEffect, useRef } from 'react';
import { Color, DoubleSide, Mesh, MeshBasicMaterial, type Object3D } from 'three';
import { StateFlag } from '../protocol/frames';
import { useSceneStore, sceneStore } from '../state/sceneStore';
import { teleopStore, useTeleop } from '../state/teleopStore';

export const HAND_BODY_PREFIX = 'hand/';
const GREEN = new Color('#1fbf5a');
const RED = new Color('#e5484d');
const CONTACT = new Color('#ffb020');
const mixed = new Color();

/** Which finger a robot hand body belongs to (`hand/index_rota2_link` -> index), or null for the palm. */
export function fingerOf(body: string, fingers: string[]): number {
  const name = body.slice(HAND_BODY_PREFIX.length);
  return fingers.findIndex((finger) => name.startsWith(`${finger}_`));
}

/**
 * The alignment overlay: a translucent shell ("ghost") around the robot hand, green while the operator's hand
 * is within tau of it and red above (recording pauses); each finger turns amber with its contact intensity.
 */
export function RobotHandOverlay() {
  const loaded = useSceneStore((s) => s.loaded);
  const fingers = useTeleop((s) => s.fingers);
  const shells = useRef<{ material: MeshBasicMaterial; finger: number }[]>([]);

  useEffect(() => {
    if (!loaded) return;
    const added: Object3D[] = [];
    const list: { material: MeshBasicMaterial; finger: number }[] = [];
    for (const [name, node] of sceneStore.getState().nodes) {
      if (!name.startsWith(HAND_BODY_PREFIX)) continue;
      const finger = fingerOf(name, fingers);
      const material = new MeshBasicMaterial({ color: RED, transparent: true, opacity: 0.35, depthWrite: false, side: DoubleSide });
      const meshes: Mesh[] = [];
      node.traverse((child) => {
        if ((child as Mesh).isMesh && !child.userData.ghost) meshes.push(child as Mesh);
      });
      for (const mesh of meshes) {
        const ghost = new Mesh(mesh.geometry, material);
        ghost.userData.ghost = true;
        ghost.name = `ghost:${mesh.name}`;
        ghost.scale.setScalar(1.12);
        ghost.renderOrder = 2;
        mesh.add(ghost);
        added.push(ghost);
      }
      list.push({ material, finger });
    }
    shells.current = list;
    return () => {
      for (const ghost of added) ghost.removeFromParent();
      for (const { material } of list) material.dispose();
      shells.current = [];
    };
  }, [loaded, fingers]);

  useFrame(() => {
    const { flags, haptics, states } = teleopStore.getState();
    const visible = states > 0;
    const base = flags & StateFlag.ALIGNED ? GREEN : RED;
    for (const { material, finger } of shells.current) {
      material.visible = visible;
      const contact = finger >= 0 ? Math.min(1, haptics[finger] ?? 0) : 0;
      mixed.copy(base).lerp(CONTACT, contact);
      material.color.copy(mixed);
      material.opacity = 0.3 + 0.45 * contact;
    }
  });
  return null;
}
