// Validates a glTF binary with the Khronos glTF validator (npm `gltf-validator`):
//   node tests/validate-glb.mjs FILE.glb
// Prints the validator's report as JSON; exits 1 when it has errors.
import { readFileSync } from "node:fs";
import validator from "gltf-validator";

const file = process.argv[2];
if (!file) {
  console.error("usage: node tests/validate-glb.mjs FILE.glb");
  process.exit(2);
}
const report = await validator.validateBytes(new Uint8Array(readFileSync(file)), {
  maxIssues: 200,
  uri: file,
});
console.log(JSON.stringify(report));
process.exitCode = report.issues.numErrors > 0 ? 1 : 0;
