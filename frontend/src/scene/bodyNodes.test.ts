import { GLTFLoader, type GLTF } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { describe, expect, it } from 'vitest';
import { bodyNodes } from './bodyNodes';

/** A glTF with body nodes flat under the scene, as the backend writes it (names with '/' are geoms). */
const GLTF_JSON = {
  asset: { version: '2.0' },
  scene: 0,
  scenes: [{ nodes: [0, 1, 2] }],
  nodes: [
    { name: 'world', children: [3] },
    { name: 'hand', translation: [0, 0, 1.05] },
    { name: 'left.finger tip' },
    { name: 'world/floor' },
  ],
};

function parse(json: object): Promise<GLTF> {
  return new Promise((resolve, reject) => new GLTFLoader().parse(JSON.stringify(json), '', resolve, reject));
}

describe('bodyNodes', () => {
  it('maps original glTF node names (before three sanitises them) to objects', async () => {
    const gltf = await parse(GLTF_JSON);
    const nodes = bodyNodes(gltf);
    expect([...nodes.keys()].sort()).toEqual(['hand', 'left.finger tip', 'world', 'world/floor']);
    expect(nodes.get('hand')!.position.z).toBeCloseTo(1.05);
    expect(nodes.get('left.finger tip')!.parent).toBe(gltf.scene);
    expect(nodes.get('world/floor')!.parent).toBe(nodes.get('world'));
  });
});
