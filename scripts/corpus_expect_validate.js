// The Khronos glTF Validator's verdict on each corpus glTF/GLB, for scripts/corpus-expect:
//   node scripts/corpus_expect_validate.js OUT.json ROOT FILE...
// (with NODE_PATH naming the node_modules holding gltf-validator). Writes, per file (relative
// to ROOT), the number of errors and the distinct error codes with their first message.
const fs = require('fs');
const path = require('path');
const validator = require('gltf-validator');

const [out, root, ...files] = process.argv.slice(2);
(async () => {
  const results = {};
  for (const rel of files) {
    const file = path.join(root, rel);
    const dir = path.dirname(file);
    try {
      const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
        uri: rel,
        maxIssues: 0,
        externalResourceFunction: (uri) =>
          new Promise((resolve, reject) => {
            fs.readFile(path.join(dir, decodeURIComponent(uri)), (err, data) =>
              err ? reject(err.toString()) : resolve(new Uint8Array(data)));
          }),
      });
      const codes = {};
      for (const m of report.issues.messages) {
        if (m.severity === 0 && !(m.code in codes)) codes[m.code] = `${m.pointer || ''} ${m.message}`.trim();
      }
      results[rel] = { errors: report.issues.numErrors, codes };
    } catch (e) {
      results[rel] = { errors: -1, codes: { EXCEPTION: String(e) } };
    }
  }
  fs.writeFileSync(out, JSON.stringify(results, null, 1));
})();
