import { useLoader } from '@react-three/fiber';
import { useLayoutEffect } from 'react';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { sceneStore } from '../state/sceneStore';
import { bodyNodes } from './bodyNodes';

/** MuJoCo is Z-up, WebXR and three are Y-up: the whole scene sits under one root rotated -90 deg about X. */
export const Z_UP_TO_Y_UP: [number, number, number] = [-Math.PI / 2, 0, 0];

/** The scene GLB (one node per body, world frame, flat under the root), loaded once. */
export function SceneModel({ url }: { url: string }) {
  const gltf = useLoader(GLTFLoader, url);
  useLayoutEffect(() => {
    gltf.scene.traverse((object) => {
      object.castShadow = true;
      object.receiveShadow = true;
    });
    sceneStore.getState().setNodes(bodyNodes(gltf));
    // the first frame with the scene in it is drawn after this commit
    requestAnimationFrame(() => sceneStore.setState((s) => (s.visibleAt === null ? { visibleAt: performance.now() } : {})));
  }, [gltf]);
  return (
    <group name="mujoco-world" rotation={Z_UP_TO_Y_UP}>
      <primitive object={gltf.scene} />
    </group>
  );
}
