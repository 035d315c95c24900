// Plain object (no import from 'vite'), so that the tests can build this app with any Vite.
export default {
  // Vite 8 needs nothing for `vite build` or the dev server. For server-side rendering
  // (ssr.js), delmesh stays external, as Vite keeps dependencies by default: Node then loads
  // it from node_modules with its .wasm (a bundle made with `ssr.noExternal` would have no
  // .wasm). An older Vite whose dev server pre-bundles delmesh away from its worker and .wasm
  // needs `optimizeDeps: { exclude: ['delmesh'] }`.
  ssr: { external: ['delmesh'] },
};
