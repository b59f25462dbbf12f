export const DEFAULT_SCENE_ID = 'tabletop';

/** The scene to open: `?scene=<id>` in the page URL, `tabletop` by default. */
export function sceneIdFromSearch(search: string): string {
  const id = new URLSearchParams(search).get('scene')?.trim();
  return id ? id : DEFAULT_SCENE_ID;
}
