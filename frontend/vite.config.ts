import react from '@vitejs/plugin-react';
import type { Plugin } from 'vite';
import { defineConfig } from 'vitest/config';

/**
 * @pmndrs/xr lazily imports its built-in emulator (IWER + devui + ~5 MB of emulated rooms). The page turns
 * it off (`emulate: false`); tests bring their own emulation. Resolve that import to a stub so none of it
 * ships in dist/.
 */
function withoutXrEmulator(): Plugin {
  const stub = '\0vrdagger:no-xr-emulator';
  return {
    name: 'vrdagger:no-xr-emulator',
    enforce: 'pre',
    resolveId(source, importer) {
      if (source === './emulate.js' && importer?.replace(/\\/g, '/').includes('/@pmndrs/xr/dist/')) return stub;
      return null;
    },
    load(id) {
      if (id !== stub) return null;
      return "export function emulate() { throw new Error('the built-in XR emulator is not bundled'); }";
    },
  };
}

// The backend serves dist/ at `/` and the API on the same origin; in `npm run dev` the API is proxied.
const backend = process.env.VRDAGGER_BACKEND ?? 'http://127.0.0.1:8000';

export default defineConfig({
  plugins: [react(), withoutXrEmulator()],
  resolve: { dedupe: ['three'] },
  build: {
    outDir: 'dist',
    emptyOutDir: true,
    chunkSizeWarningLimit: 1500,
  },
  server: {
    proxy: {
      '/api': backend,
      '/ws': { target: backend.replace(/^http/, 'ws'), ws: true },
    },
  },
  test: {
    include: ['src/**/*.test.ts'],
    environment: 'node',
  },
});
