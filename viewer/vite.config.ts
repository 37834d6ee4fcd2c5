// The player is built into one self-contained HTML file (every script and style inlined), so
// `manikin view --export-html` can embed a result into it and the file works offline from disk.
import { defineConfig } from "vite";
import { viteSingleFile } from "vite-plugin-singlefile";

export default defineConfig({
  base: "./",
  plugins: [viteSingleFile()],
  build: { outDir: "dist", emptyOutDir: true, chunkSizeWarningLimit: 2000 },
});
