import type { Object3D } from 'three';
import type { GLTF } from 'three/examples/jsm/loaders/GLTFLoader.js';

/**
 * Map MuJoCo body names to the glTF nodes of a loaded scene. GLTFLoader sanitises node names (no `.`, `/`,
 * `:`, `[`, `]`, spaces), so the original glTF node name is looked up through the parser's associations;
 * the object's (sanitised) name is the fallback.
 */
export function bodyNodes(gltf: GLTF): Map<string, Object3D> {
  const nodes = new Map<string, Object3D>();
  const jsonNodes = (gltf.parser.json as { nodes?: { name?: string }[] }).nodes ?? [];
  gltf.scene.traverse((object) => {
    const index = gltf.parser.associations.get(object)?.nodes;
    const original = index !== undefined ? jsonNodes[index]?.name : undefined;
    const name = original ?? object.name;
    if (name && !nodes.has(name)) nodes.set(name, object);
  });
  return nodes;
}
