#!/usr/bin/env node
// node-mavlink (npm, generated from MAVLink's XML by other hands) as the independent check of
// the codec, for every message the bridge uses:
//   1. CRC_EXTRA, payload length and every field's wire offset, type and extension flag agree;
//   2. frames our codec writes (full, short text, without extensions, all zero, and one with a
//      corrupted checksum) decode in node-mavlink to the same header and field values, and the
//      corrupted one is rejected;
//   3. frames node-mavlink writes (its own values; full, truncated by zero tails, all zero, and
//      one with a corrupted checksum) decode in ours to the values it wrote, and the corrupted
//      one is rejected.
//   node node_mavlink_check.js NPM_PREFIX MAVLINK_ORACLE
// Exit 0 when everything agrees; 1 with a list of the differences otherwise, or when
// node-mavlink is not installed (./pcvpc setup installs it into build/npm).
'use strict';
const path = require('path');
const { spawnSync } = require('child_process');
const { once } = require('events');

const [npmArg, oracle] = process.argv.slice(2);
if (!npmArg || !oracle) {
  console.error('usage: node_mavlink_check.js NPM_PREFIX MAVLINK_ORACLE');
  process.exit(2);
}
const npmPrefix = path.resolve(npmArg);
let mav;
try {
  mav = require(path.join(npmPrefix, 'node_modules', 'node-mavlink'));
} catch (e) {
  console.error(`node-mavlink is not installed under ${npmPrefix} (${e.code || e.message}): ` +
                'run ./pcvpc setup, which installs the npm oracles into build/npm');
  process.exit(1);
}
const version = require(path.join(npmPrefix, 'node_modules', 'node-mavlink', 'package.json')).version;
const REGISTRY = { ...mav.minimal.REGISTRY, ...mav.common.REGISTRY };

const problems = [];
const fail = (what) => problems.push(what);

function runOracle(args, input) {
  const r = spawnSync(oracle, args, { input, encoding: 'utf8', maxBuffer: 64 << 20 });
  if (r.status !== 0) {
    console.error(`${oracle} ${args.join(' ')} failed: ${r.stderr}`);
    process.exit(1);
  }
  return r.stdout.split('\n').filter((l) => l.length > 0).map((l) => JSON.parse(l));
}

// --- 1. descriptions ---------------------------------------------------------------------------
const ours = runOracle(['describe']);
const baseType = (t) => (t === 'uint8_t_mavlink_version' ? 'uint8_t' : t.replace('[]', ''));
console.log(`node-mavlink ${version}: message, id, CRC_EXTRA (ours / node-mavlink), payload bytes`);
for (const m of ours) {
  const clazz = REGISTRY[m.id];
  if (!clazz) {
    fail(`${m.name}: id ${m.id} not in node-mavlink`);
    continue;
  }
  console.log(`  ${m.name.padEnd(22)} ${String(m.id).padStart(3)}  ${String(m.crc_extra).padStart(3)} / ` +
              `${String(clazz.MAGIC_NUMBER).padStart(3)}   ${m.max_length} / ${clazz.PAYLOAD_LENGTH}`);
  if (clazz.MSG_NAME !== m.name) fail(`${m.name}: node-mavlink names id ${m.id} ${clazz.MSG_NAME}`);
  if (clazz.MAGIC_NUMBER !== m.crc_extra) fail(`${m.name}: CRC_EXTRA ${m.crc_extra} vs ${clazz.MAGIC_NUMBER}`);
  if (clazz.PAYLOAD_LENGTH !== m.max_length) fail(`${m.name}: length ${m.max_length} vs ${clazz.PAYLOAD_LENGTH}`);
  if (clazz.FIELDS.length !== m.fields.length) fail(`${m.name}: ${m.fields.length} fields vs ${clazz.FIELDS.length}`);
  let base = 0;
  for (const f of clazz.FIELDS) {
    const o = m.fields.find((x) => x.name === f.source);
    if (!f.extension) base += f.size * (f.length || 1);
    if (!o) {
      fail(`${m.name}.${f.source}: not in our description`);
      continue;
    }
    if (o.offset !== f.offset) fail(`${m.name}.${f.source}: offset ${o.offset} vs ${f.offset}`);
    if (o.extension !== f.extension) fail(`${m.name}.${f.source}: extension ${o.extension} vs ${f.extension}`);
    if (o.type !== baseType(f.type)) fail(`${m.name}.${f.source}: type ${o.type} vs ${f.type}`);
    if (o.array_length !== (f.length || 0)) fail(`${m.name}.${f.source}: length ${o.array_length} vs ${f.length}`);
  }
  if (base !== m.base_length) fail(`${m.name}: base length ${m.base_length} vs ${base}`);
}

// --- helpers -------------------------------------------------------------------------------------
/// Splits and parses one byte buffer with node-mavlink's stream classes.
async function nodeParse(buffer) {
  const splitter = new mav.MavLinkPacketSplitter();
  const parser = new mav.MavLinkPacketParser();
  const packets = [];
  splitter.pipe(parser);
  parser.on('data', (p) => packets.push(p));
  splitter.write(buffer);
  splitter.end();
  await once(parser, 'end');
  return { packets, invalid: splitter.invalidPackages, unknown: splitter.unknownPackagesCount };
}

/// Our JSON value of a field against node-mavlink's, typed by node-mavlink's field.
function sameValue(field, ourValue, nodeValue) {
  const t = field.type.replace('[]', '');
  const one = (a, b) => {
    if (t === 'float') return Math.fround(Number(a)) === b || (Number.isNaN(b) && a === 'NaN');
    if (t === 'double') return Number(a) === b;
    if (t === 'int64_t' || t === 'uint64_t') return BigInt(a) === BigInt(b);
    return Number(a) === Number(b);
  };
  if (t === 'char' && field.length > 0) return ourValue === nodeValue;
  if (field.length > 0) {
    if (!Array.isArray(ourValue) || ourValue.length !== field.length) return false;
    for (let i = 0; i < field.length; ++i) if (!one(ourValue[i], nodeValue[i])) return false;
    return true;
  }
  return one(ourValue, nodeValue);
}

function compareFields(what, clazz, ourValues, nodeInstance) {
  for (const f of clazz.FIELDS) {
    const n = nodeInstance[f.name];
    if (!sameValue(f, ourValues[f.source], n)) {
      fail(`${what}.${f.source}: ours ${JSON.stringify(ourValues[f.source])}, node-mavlink ` +
           `${typeof n === 'bigint' ? n.toString() : JSON.stringify(n)}`);
    }
  }
}

// --- 2. our frames in node-mavlink ----------------------------------------------------------------
async function oursToNode() {
  const cases = runOracle(['write']);
  let checked = 0;
  for (const c of cases) {
    const what = `ours→node ${c.name}/${c.case}`;
    const { packets, invalid } = await nodeParse(Buffer.from(c.hex, 'hex'));
    if (c.expect === 'rejected') {
      if (packets.length !== 0 || invalid < 1) fail(`${what}: a corrupted checksum was accepted`);
      ++checked;
      continue;
    }
    if (packets.length !== 1) {
      fail(`${what}: node-mavlink found ${packets.length} packets (invalid ${invalid})`);
      continue;
    }
    const p = packets[0];
    const h = p.header;
    if (h.msgid !== c.id || h.seq !== c.seq || h.sysid !== c.sysid || h.compid !== c.compid ||
        h.payloadLength !== c.len) {
      fail(`${what}: header ${JSON.stringify(h)} vs ours id ${c.id} seq ${c.seq} len ${c.len}`);
    }
    const clazz = REGISTRY[c.id];
    compareFields(what, clazz, c.values, p.protocol.data(p.payload, clazz));
    ++checked;
  }
  return { checked, cases: cases.length };
}

// --- 3. node-mavlink's frames in ours --------------------------------------------------------------
/// node-mavlink's own values for a field: distinct per message, field and element.
function nodeValue(f, k, i) {
  const t = f.type.replace('[]', '');
  const x = 7 * k + 3 * i + 1;
  switch (t) {
    case 'float': return Math.fround(x * 0.375 - 11.5);
    case 'double': return x * 0.125 - 3.0;
    case 'int8_t': return (x % 120) - 60 || 1;
    case 'uint8_t': case 'uint8_t_mavlink_version': return (x % 250) + 1;
    case 'int16_t': return (x * 97 % 30000) - 15000 || 1;
    case 'uint16_t': return (x * 211) % 65000 + 1;
    case 'int32_t': return (x * 104729) - 1000000;
    case 'uint32_t': return (x * 2654435761) % 4294967296 || 1;
    case 'int64_t': return BigInt(x) * -1234567890123n;
    case 'uint64_t': return BigInt(x) * 9876543210987n;
    default: throw new Error(`no value for ${f.type}`);
  }
}

function nodeMessage(clazz, k, mode) {
  const m = new clazz();
  for (const f of clazz.FIELDS) {
    const zero = mode === 'zeros' || (mode === 'truncated' && (f.extension || f === clazz.FIELDS[clazz.FIELDS.length - 1]));
    const t = f.type.replace('[]', '');
    if (t === 'char' && f.length > 0) {
      m[f.name] = zero ? '' : 'node-mavlink'.slice(0, Math.min(12, f.length));
    } else if (f.length > 0) {
      m[f.name] = Array.from({ length: f.length }, (_, i) => (zero ? (t.endsWith('64_t') ? 0n : 0) : nodeValue(f, k, i)));
    } else {
      m[f.name] = zero ? (t.endsWith('64_t') ? 0n : 0) : nodeValue(f, k, 0);
    }
  }
  return m;
}

function jsonOf(clazz, m) {
  const v = {};
  for (const f of clazz.FIELDS) {
    const x = m[f.name];
    v[f.source] = Array.isArray(x) ? x.map((e) => (typeof e === 'bigint' ? e.toString() : e))
                                   : typeof x === 'bigint' ? x.toString() : x;
  }
  return v;
}

function nodeToOurs() {
  const protocol = new mav.MavLinkProtocolV2(5, 6);
  const sent = [];
  let seq = 0;
  ours.forEach((d, k) => {
    const clazz = REGISTRY[d.id];
    for (const mode of ['full', 'truncated', 'zeros', 'corrupt_crc']) {
      const m = nodeMessage(clazz, k, mode === 'corrupt_crc' ? 'full' : mode);
      const buf = Buffer.from(protocol.serialize(m, seq));
      if (mode === 'corrupt_crc') buf[buf.length - 2] ^= 0x33;
      sent.push({ name: d.name, id: d.id, mode, seq, len: buf[1], clazz, values: jsonOf(clazz, m), hex: buf.toString('hex') });
      seq = (seq + 1) % 256;
    }
  });
  const out = runOracle(['read'], sent.map((s) => s.hex).join('\n') + '\n');
  const frames = new Map();
  const counters = new Map();
  for (const o of out) (o.counters ? counters : frames).set(o.line, o);
  sent.forEach((s, line) => {
    const what = `node→ours ${s.name}/${s.mode} (len ${s.len})`;
    const f = frames.get(line);
    const c = counters.get(line).counters;
    if (s.mode === 'corrupt_crc') {
      if (f || c.bad_crc < 1) fail(`${what}: a corrupted checksum was accepted`);
      return;
    }
    if (!f) {
      fail(`${what}: rejected by ours (${JSON.stringify(c)})`);
      return;
    }
    if (f.id !== s.id || f.seq !== s.seq || f.sysid !== 5 || f.compid !== 6 || f.len !== s.len) {
      fail(`${what}: header ${JSON.stringify(f)}`);
    }
    // Ours in node-mavlink's terms: compare our decoded values with what node-mavlink set.
    for (const fd of s.clazz.FIELDS) {
      const n = s.values[fd.source];
      const nv = Array.isArray(n) ? n.map((e) => (typeof e === 'string' ? BigInt(e) : e))
                                  : (fd.type.startsWith('int64') || fd.type.startsWith('uint64')) && fd.length === 0 ? BigInt(n) : n;
      if (!sameValue(fd, f.values[fd.source], nv)) {
        fail(`${what}.${fd.source}: node-mavlink wrote ${JSON.stringify(n)}, ours read ` +
             `${JSON.stringify(f.values[fd.source])}`);
      }
    }
  });
  const lens = sent.filter((s) => s.mode === 'zeros').map((s) => s.len);
  return { checked: sent.length, zeroLens: [...new Set(lens)] };
}

(async () => {
  const a = await oursToNode();
  const b = nodeToOurs();
  console.log(`ours → node-mavlink: ${a.checked} of ${a.cases} frames agree or are rejected as they must`);
  console.log(`node-mavlink → ours: ${b.checked} frames (all-zero payloads written by node-mavlink ` +
              `with length ${b.zeroLens.join(', ')})`);
  if (problems.length > 0) {
    console.log(`${problems.length} differences:`);
    for (const p of problems.slice(0, 200)) console.log(`  ${p}`);
    process.exit(1);
  }
  console.log(`all ${ours.length} messages agree with node-mavlink ${version}`);
})();
