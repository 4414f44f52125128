// check_mcap.mjs — decodes an MCAP file written by cellmate (mcap_write_sample) with the Foxglove
// libraries and compares every message with the values the writer reports in expected.json.
//
//   node check_mcap.mjs <sample.mcap> <expected.json>
//
// Checks: the stream reader (@mcap/core McapStreamReader) reads magic..footer..magic with no leftover
// bytes; the indexed reader (McapIndexedReader) finds the summary (and validates the summary CRC), whose
// Statistics match; the data-section CRC in DataEnd equals zlib.crc32 of bytes [0, DataEnd); every schema
// is ros2msg and parses with @foxglove/rosmsg (ros2 mode); every message decodes with
// @foxglove/rosmsg2-serialization and deep-equals the expected values; every prefix of the file (a crash
// at any byte) stream-reads as a prefix of the messages. Exit code 0 = all good.
import {parse} from '@foxglove/rosmsg';
import {MessageReader} from '@foxglove/rosmsg2-serialization';
import {McapIndexedReader, McapStreamReader, TempBuffer} from '@mcap/core';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import zlib from 'node:zlib';

const [mcapPath, expectedPath] = process.argv.slice(2);
if (!mcapPath || !expectedPath) {
  console.error('usage: node check_mcap.mjs <sample.mcap> <expected.json>');
  process.exit(2);
}
const bytes = new Uint8Array(fs.readFileSync(mcapPath));
const expected = JSON.parse(fs.readFileSync(expectedPath, 'utf8'));

// Typed arrays (float64[], uint8[], int8[]) and bigint -> plain JSON values, for deepEqual.
// rosmsg2-serialization returns builtin_interfaces/Time as Foxglove's {sec, nsec}; the .msg field is
// `nanosec`, which is what expected.json uses, so rename it back (the bytes are the same uint32).
function plain(v) {
  if (ArrayBuffer.isView(v)) return Array.from(v);
  if (Array.isArray(v)) return v.map(plain);
  if (typeof v === 'bigint') return Number(v);
  if (v && typeof v === 'object') {
    const keys = Object.keys(v);
    if (keys.length === 2 && keys.includes('sec') && keys.includes('nsec')) return {sec: v.sec, nanosec: v.nsec};
    return Object.fromEntries(Object.entries(v).map(([k, x]) => [k, plain(x)]));
  }
  return v;
}

// --- stream reader: every record -------------------------------------------------------------------
const stream = new McapStreamReader({validateCrcs: true});
stream.append(bytes);
const schemas = new Map();
const channels = new Map();
const messages = [];
let header;
let dataEnd;
let footer;
for (let rec; (rec = stream.nextRecord());) {
  switch (rec.type) {
    case 'Header':
      header = rec;
      break;
    case 'Schema':
      schemas.set(rec.id, rec);
      break;
    case 'Channel':
      channels.set(rec.id, rec);
      break;
    case 'Message':
      messages.push(rec);
      break;
    case 'DataEnd':
      dataEnd = rec;
      break;
    case 'Footer':
      footer = rec;
      break;
    default:
      break;
  }
}
assert.ok(stream.done(), 'stream reader did not reach the trailing magic');
assert.ok(header && dataEnd && footer, 'Header, DataEnd and Footer must all be present');
assert.equal(header.profile, expected.profile);
assert.equal(header.library, expected.library);

// --- indexed reader: summary section + summary CRC ------------------------------------------------
const indexed = await McapIndexedReader.Initialize({readable: new TempBuffer(bytes)});
assert.ok(indexed.statistics, 'no Statistics record in the summary');
assert.equal(Number(indexed.statistics.messageCount), messages.length);
assert.equal(indexed.schemasById.size, schemas.size);
assert.equal(indexed.channelsById.size, channels.size);
assert.notEqual(footer.summaryCrc, 0, 'summary CRC expected to be computed');
const summaryStart = Number(indexed.footer.summaryStart);
assert.ok(summaryStart > 0);
// DataEnd is the 13-byte record just before the summary: CRC of every byte before it.
assert.equal(bytes[summaryStart - 13], 0x0f);
assert.equal(dataEnd.dataSectionCrc, zlib.crc32(bytes.subarray(0, summaryStart - 13)), 'data section CRC');

// --- schemas and messages --------------------------------------------------------------------------
const readers = new Map();
for (const [topic, want] of Object.entries(expected.topics)) {
  const ch = [...channels.values()].find((c) => c.topic === topic);
  assert.ok(ch, `no channel for ${topic}`);
  assert.equal(ch.messageEncoding, 'cdr');
  const schema = schemas.get(ch.schemaId);
  assert.ok(schema, `no schema for ${topic}`);
  assert.equal(schema.name, want.schema);
  assert.equal(schema.encoding, 'ros2msg');
  const text = new TextDecoder().decode(schema.data);
  assert.equal(text, want.schema_text);
  const defs = parse(text, {ros2: true});
  assert.ok(defs.length >= 1);
  readers.set(ch.id, new MessageReader(defs));

  const got = messages.filter((m) => m.channelId === ch.id);
  assert.equal(got.length, want.messages.length, `${topic}: message count`);
  got.forEach((m, i) => {
    const w = want.messages[i];
    assert.equal(m.sequence, w.sequence, `${topic}[${i}] sequence`);
    assert.equal(m.logTime, BigInt(w.log_time), `${topic}[${i}] log_time`);
    assert.equal(m.publishTime, BigInt(w.publish_time), `${topic}[${i}] publish_time`);
    const decoded = plain(readers.get(ch.id).readMessage(m.data));
    assert.deepEqual(decoded, w.msg, `${topic}[${i}] decoded value`);
  });
}
assert.equal(channels.size, Object.keys(expected.topics).length, 'unexpected extra channels');
// --- crash safety as another reader sees it: every prefix of the file stream-reads without error,
// yields a prefix of the messages (byte-identical), and is never "done" before the end.
let lastCount = 0;
for (let cut = 0; cut < bytes.length; ++cut) {
  const r = new McapStreamReader({validateCrcs: true});
  r.append(bytes.subarray(0, cut));
  const got = [];
  for (let rec; (rec = r.nextRecord());) {
    if (rec.type === 'Message') got.push(rec);
  }
  assert.ok(!r.done(), `cut at ${cut}: reported done`);
  assert.ok(got.length >= lastCount && got.length <= messages.length, `cut at ${cut}: message count`);
  got.forEach((m, i) => assert.deepEqual(m.data, messages[i].data, `cut at ${cut}: message ${i}`));
  lastCount = got.length;
}
assert.equal(lastCount, messages.length, 'all messages are complete before the summary');

console.log(
    `mcap interop OK: ${schemas.size} schemas, ${channels.size} channels, ${messages.length} messages, ` +
    `${bytes.length} prefixes stream-read`);
