// Plain object (no import from 'vite'), so that the tests can build this app with any Vite.
export default {
  // The dev server's dependency pre-bundling would move delmesh's files away from its .wasm
  // and worker, which it finds with new URL(..., import.meta.url): leave it out.
  optimizeDeps: { exclude: ['delmesh'] },
};
