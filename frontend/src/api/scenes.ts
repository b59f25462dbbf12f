export interface SceneSummary {
  id: string;
  name: string;
}

export async function listScenes(signal?: AbortSignal): Promise<SceneSummary[]> {
  const response = await fetch('/api/scenes', { headers: { Accept: 'application/json' }, signal });
  if (!response.ok) throw new Error(`${response.status} ${response.statusText}`);
  const scenes = (await response.json()) as unknown;
  return Array.isArray(scenes) ? (scenes as SceneSummary[]).filter((s) => typeof s?.id === 'string') : [];
}
