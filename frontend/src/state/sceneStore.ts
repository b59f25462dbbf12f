import type { Object3D } from 'three';
import { createStore } from 'zustand/vanilla';
import { useStore } from 'zustand';

/** The loaded scene: body name -> three node (MuJoCo world frame, under the Z-up -> Y-up root). */
export interface SceneState {
  nodes: Map<string, Object3D>;
  loaded: boolean;
  loadError: string | null;
  /** The GLB this page shows (null until the session or the playback says which). */
  glbUrl: string | null;
  /** performance.now() when the scene became visible (the navigation-to-scene benchmark reads it). */
  visibleAt: number | null;
  setGlbUrl: (url: string) => void;
  setNodes: (nodes: Map<string, Object3D>) => void;
  setLoadError: (message: string) => void;
}

export const sceneStore = createStore<SceneState>()((set) => ({
  nodes: new Map(),
  loaded: false,
  loadError: null,
  glbUrl: null,
  visibleAt: null,
  setGlbUrl: (glbUrl) => set({ glbUrl }),
  setNodes: (nodes) => set({ nodes, loaded: true, loadError: null }),
  setLoadError: (message) => set({ loadError: message }),
}));

export function useSceneStore<T>(selector: (state: SceneState) => T): T {
  return useStore(sceneStore, selector);
}
