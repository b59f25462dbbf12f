import { OrbitControls } from '@react-three/drei';
import { useThree } from '@react-three/fiber';
import { useEffect } from 'react';
import type { PerspectiveCamera, Vector3 } from 'three';
import { useSceneStore } from '../state/sceneStore';
import { framingBox, framingView } from './framing';

interface Controls {
  target: Vector3;
  update: () => void;
}

/** Desktop orbit camera; frames the scene once it is loaded (the XR session overrides the camera). */
export function CameraRig() {
  const loaded = useSceneStore((s) => s.loaded);
  const camera = useThree((s) => s.camera) as PerspectiveCamera;
  const scene = useThree((s) => s.scene);
  const controls = useThree((s) => s.controls) as unknown as Controls | null;

  useEffect(() => {
    if (!loaded || !controls) return;
    const root = scene.getObjectByName('mujoco-world') ?? scene;
    const { position, target } = framingView(framingBox(root), camera.fov);
    camera.position.copy(position);
    controls.target.copy(target);
    controls.update();
  }, [loaded, controls, camera, scene]);

  return <OrbitControls makeDefault enableDamping dampingFactor={0.15} maxPolarAngle={Math.PI * 0.495} />;
}
