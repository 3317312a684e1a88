// Runs a pmfsm bundle's controller graph (controller.onnx) from Node.js over a sensor log.
//
//   node run_bundle.js BUNDLE_DIR SENSOR_LOG.json OUT.json
//
// The log is {"robots": B, "steps": [{quaternion: [B][4], angular_velocity: [B][3],
// forward_velocity: [B][1], target_velocity: [B][1], contacts: [B][L], joint_pos: [B][3L]}]}
// (units and frames: docs/deploy.md). OUT.json gets {"joint_targets": [steps][B][3L] rad,
// "nonfinite": [steps][B]}. Like pmfsm.deploy.Controller: one graph call per step for all
// robots, the state fed back (next_<dtype> -> state_<dtype>), reset at the first step, and a
// robot whose graph output is not finite keeps its last finite targets (the home pose
// before it has any) and its state.
"use strict";
const crypto = require("crypto");
const fs = require("fs");
const path = require("path");
const ort = require("onnxruntime-node");

const ARRAYS = { float32: Float32Array, float64: Float64Array, int64: BigInt64Array, bool: Uint8Array };

function fail(message) {
  process.stderr.write(`error: ${message}\n`);
  process.exit(1);
}

function loadManifest(dir) {
  const file = path.join(dir, "manifest.json");
  const manifest = JSON.parse(fs.readFileSync(file, "utf8"));
  if (manifest.format !== "pmfsm-bundle" || manifest.version !== 2) {
    fail(`${file}: not a pmfsm bundle of version 2`);
  }
  const graph = path.join(dir, manifest.graph.file);
  const digest = crypto.createHash("sha256").update(fs.readFileSync(graph)).digest("hex");
  if (digest !== manifest.files[manifest.graph.file]) {
    fail(`${graph}: its sha256 is not the one manifest.json records (field files.${manifest.graph.file})`);
  }
  return { manifest, graph };
}

// a [B, ...] tensor of the declared dtype from nested arrays (or zeros)
function tensor(spec, robots, nested) {
  const dims = [robots, ...spec.shape.slice(1)];
  const size = dims.reduce((a, b) => a * b, 1);
  const data = new ARRAYS[spec.dtype](size);
  if (nested !== undefined) {
    const flat = [nested].flat(Infinity);
    if (flat.length !== size) fail(`sensor ${spec.name}: ${flat.length} values, expected ${size}`);
    flat.forEach((v, i) => {
      data[i] = spec.dtype === "int64" ? BigInt(v) : spec.dtype === "bool" ? (v ? 1 : 0) : v;
    });
  }
  return new ort.Tensor(spec.dtype, data, dims);
}

async function main() {
  const [dir, logFile, outFile] = process.argv.slice(2);
  if (!outFile) fail("usage: node run_bundle.js BUNDLE_DIR SENSOR_LOG.json OUT.json");
  const { manifest, graph } = loadManifest(dir);
  const log = JSON.parse(fs.readFileSync(logFile, "utf8"));
  const robots = log.robots;
  const session = await ort.InferenceSession.create(graph, {
    executionProviders: ["cpu"], intraOpNumThreads: 1, interOpNumThreads: 1,
  });
  const inputs = Object.fromEntries(manifest.graph.inputs.map((s) => [s.name, s]));
  const outputs = Object.fromEntries(manifest.graph.outputs.map((s) => [s.name, s]));
  for (const name of session.inputNames) if (!(name in inputs)) fail(`graph input ${name} is not in manifest.json`);
  const state = {};
  // the state: one packed tensor per dtype, state_<dtype> in, next_<dtype> out
  const stateNames = manifest.graph.inputs.filter((s) => s.name.startsWith("state_"))
    .map((s) => s.name.slice(6));
  for (const name of stateNames) state[name] = tensor(outputs[`next_${name}`], robots);
  const width = 3 * manifest.robot.legs.length;
  const nominal = manifest.robot.nominal.flat();
  let held = Array.from({ length: robots }, () => nominal.slice());
  let reset = Array(robots).fill(true);
  const result = { joint_targets: [], nonfinite: [] };
  for (const reading of log.steps) {
    const feeds = {};
    for (const name of session.inputNames) {
      if (name === "reset") feeds.reset = tensor(inputs.reset, robots, reset);
      else if (name.startsWith("state_")) feeds[name] = state[name.slice(6)];
      else feeds[name] = tensor(inputs[name], robots, reading[name]);
    }
    const out = await session.run(feeds);
    const finite = out.finite.data;
    const targets = out.joint_targets.data;
    for (let b = 0; b < robots; b++) {
      if (finite[b]) {
        held[b] = Array.from(targets.subarray(b * width, (b + 1) * width));
        reset[b] = false;
      }
    }
    for (const name of stateNames) {
      const next = out[`next_${name}`];
      const per = next.data.length / robots;
      const merged = state[name].data.slice();
      for (let b = 0; b < robots; b++) {
        if (finite[b]) merged.set(next.data.subarray(b * per, (b + 1) * per), b * per);
      }
      state[name] = new ort.Tensor(next.type, merged, next.dims);
    }
    result.joint_targets.push(held.map((row) => row.slice()));
    result.nonfinite.push(Array.from(finite, (f) => !f));
  }
  fs.writeFileSync(outFile, JSON.stringify(result));
}

main().catch((err) => fail(err.message));
