import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
// @ts-expect-error plain ESM script without types
import { generate, SCHEMA_FILE } from '../../scripts/gen-api.mjs';

describe('the committed OpenAPI types', () => {
  it('match the schema the backend emits now (run `npm run gen:api` when this fails)', async () => {
    const fresh: string = await generate();
    expect(readFileSync(SCHEMA_FILE as string, 'utf8')).toBe(fresh);
  }, 60_000);
});
