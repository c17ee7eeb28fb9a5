import { defineConfig } from 'vite'

// Relative asset paths: the bridge serves dist/ at its root on 127.0.0.1.
export default defineConfig({ base: './', build: { outDir: 'dist', emptyOutDir: true } })
