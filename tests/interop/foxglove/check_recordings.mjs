// Reads MCAP files written by `pliant record` with the libraries Foxglove uses (@mcap/core,
// @mcap/support, @foxglove/omgidl-parser, @foxglove/omgidl-serialization) and checks them.
//
//   node check_recordings.mjs --pliant PATH
//        --file F.mcap --compression none|zstd|lz4 [--count TOPIC=N]... [--image TOPIC=WxH]
//        [--file ...]
//   node check_recordings.mjs --cut-in-last-chunk IN.mcap OUT.mcap
//
// Per file: McapStreamReader (every record, chunk CRCs, a complete file up to the footer) and
// McapIndexedReader (summary CRC, statistics, chunk index with the expected compression,
// message indexes, messages with CRCs); the data section CRC recomputed; every schema parsed
// with parseIDL and every message decoded with MessageReader of its channel's schema. Checks:
// no error; per-channel message counts equal across both readers, the statistics and
// `pliant bag info`; --count TOPIC=N exact counts; header.seq strictly increasing and
// header.stamp_ns non-decreasing per channel and writer; VectorStamped data[0] == header.seq
// from seq 0 (the recording starts at the first sample); --image: the publisher's size,
// encoding, frame_id and pixel pattern; a task result's success. Exit 0 when all hold, 1 with
// every failure listed otherwise.

import { execFileSync } from "node:child_process";
import { readFileSync, writeFileSync } from "node:fs";

import { crc32 } from "@foxglove/crc";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";

const failures = [];
const fail = (file, what) => failures.push(`${file}: ${what}`);

function parseArgs(argv) {
  const files = [];
  let pliant = "";
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i];
    const value = () => {
      if (i + 1 >= argv.length) throw new Error(`${a} needs a value`);
      return argv[++i];
    };
    const keyed = (text) => {
      const eq = text.lastIndexOf("=");
      if (eq <= 0) throw new Error(`${a} ${text}: expected TOPIC=VALUE`);
      return [text.slice(0, eq), text.slice(eq + 1)];
    };
    if (a === "--pliant") pliant = value();
    else if (a === "--file") files.push({ path: value(), compression: undefined, counts: new Map(), images: new Map() });
    else if (files.length === 0) throw new Error(`${a}: before the first --file`);
    else if (a === "--compression") files.at(-1).compression = value();
    else if (a === "--count") {
      const [t, n] = keyed(value());
      files.at(-1).counts.set(t, Number(n));
    } else if (a === "--image") {
      const [t, wh] = keyed(value());
      const [w, h] = wh.split("x").map(Number);
      files.at(-1).images.set(t, { width: w, height: h });
    } else throw new Error(`unknown argument ${a}`);
  }
  if (!pliant || files.length === 0) throw new Error("usage: --pliant PATH --file F --compression C ...");
  for (const f of files) {
    if (!["none", "zstd", "lz4"].includes(f.compression)) throw new Error(`${f.path}: --compression none|zstd|lz4`);
  }
  return { pliant, files };
}

/// Per-channel message counts from `pliant bag info`'s channel table.
function bagInfoCounts(pliant, path) {
  const text = execFileSync(pliant, ["bag", "info", path], { encoding: "utf8" });
  const counts = new Map();
  let inChannels = false;
  for (const line of text.split("\n")) {
    if (line.startsWith("channels:")) {
      inChannels = true;
      continue;
    }
    if (inChannels && /^\S/.test(line)) inChannels = false;
    // "   id topic   schema   messages   rate Hz  qos"
    const m = inChannels && line.match(/^\s+(\d+)\s+(\S+)\s+(\S+)\s+(\d+)\s+[\d.]+\s/);
    if (m) counts.set(m[2], Number(m[4]));
  }
  return counts;
}

/// The whole file through McapStreamReader: every record, chunk CRCs validated.
function streamRead(file, bytes, handlers) {
  const reader = new McapStreamReader({ decompressHandlers: handlers, validateCrcs: true, includeChunks: true });
  reader.append(bytes);
  const out = { counts: new Map(), channels: new Map(), chunks: 0, compressions: new Set(), dataEnd: undefined };
  for (let r; (r = reader.nextRecord()); ) {
    if (r.type === "Channel") out.channels.set(r.id, r.topic);
    else if (r.type === "Message") out.counts.set(r.channelId, (out.counts.get(r.channelId) ?? 0) + 1);
    else if (r.type === "Chunk") {
      out.chunks += 1;
      out.compressions.add(r.compression);
    } else if (r.type === "DataEnd") out.dataEnd = r;
  }
  if (!reader.done()) fail(file, `McapStreamReader: not a complete MCAP file (${reader.bytesRemaining()} bytes left)`);
  return out;
}

const expectedCompression = (c) => (c === "none" ? "" : c);

async function checkFile(pliant, spec, handlers) {
  const file = spec.path;
  const bytes = new Uint8Array(readFileSync(file));
  const stream = streamRead(file, bytes, handlers);
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
  };
  const indexed = await McapIndexedReader.Initialize({ readable, decompressHandlers: handlers });

  // Structure: summary, chunk index, message indexes, the data section CRC.
  if (indexed.chunkIndexes.length === 0) fail(file, "no chunk index in the summary");
  for (const ci of indexed.chunkIndexes) {
    if (ci.compression !== expectedCompression(spec.compression))
      fail(file, `chunk at ${ci.chunkStartOffset}: compression '${ci.compression}', expected '${spec.compression}'`);
    if (ci.messageIndexOffsets.size === 0) fail(file, `chunk at ${ci.chunkStartOffset}: no message index`);
  }
  if (stream.chunks !== indexed.chunkIndexes.length)
    fail(file, `${stream.chunks} chunks in the data section, ${indexed.chunkIndexes.length} in the chunk index`);
  if (!stream.dataEnd) fail(file, "no DataEnd record");
  else if (stream.dataEnd.dataSectionCrc !== 0) {
    const crc = crc32(bytes.subarray(0, Number(indexed.dataEndOffset)));
    if (crc !== stream.dataEnd.dataSectionCrc)
      fail(file, `data section CRC ${crc}, DataEnd says ${stream.dataEnd.dataSectionCrc}`);
  } else fail(file, "DataEnd carries no data section CRC");
  if (indexed.footer.summaryCrc === 0) fail(file, "Footer carries no summary CRC");  // validated by Initialize
  if (!indexed.statistics) fail(file, "no Statistics record");
  else if (indexed.chunkIndexes.length > 0) {
    // Foxglove's timeline spans the chunk index's message times (McapIndexedIterableSource).
    const start = indexed.chunkIndexes.reduce((t, c) => (c.messageStartTime < t ? c.messageStartTime : t), 2n ** 64n);
    const end = indexed.chunkIndexes.reduce((t, c) => (c.messageEndTime > t ? c.messageEndTime : t), 0n);
    if (start !== indexed.statistics.messageStartTime || end !== indexed.statistics.messageEndTime)
      fail(file, `chunk index spans ${start}..${end}, statistics ${indexed.statistics.messageStartTime}..` +
        `${indexed.statistics.messageEndTime} (a chunk without messages?)`);
  }

  // Schemas: omgidl, parsed by Foxglove's parser; channels: cdr.
  const readers = new Map();  // channel id -> MessageReader
  for (const [id, ch] of indexed.channelsById) {
    if (ch.messageEncoding !== "cdr") fail(file, `${ch.topic}: message encoding '${ch.messageEncoding}'`);
    const schema = indexed.schemasById.get(ch.schemaId);
    if (!schema) {
      fail(file, `${ch.topic}: no schema`);
      continue;
    }
    if (schema.encoding !== "omgidl") fail(file, `${ch.topic}: schema encoding '${schema.encoding}'`);
    try {
      const defs = parseIDL(new TextDecoder().decode(schema.data));
      readers.set(id, new MessageReader(schema.name, defs));
    } catch (e) {
      fail(file, `schema ${schema.name} (${ch.topic}): parseIDL/MessageReader: ${e.message}`);
    }
  }

  // Every message, decoded.
  const counts = new Map();
  const last = new Map();  // channel + writer -> {seq, stamp}
  let decoded = 0;
  const results = [];
  const firstSeq = new Map();
  for await (const m of indexed.readMessages({ validateCrcs: true })) {
    const ch = indexed.channelsById.get(m.channelId);
    counts.set(m.channelId, (counts.get(m.channelId) ?? 0) + 1);
    const reader = readers.get(m.channelId);
    if (!reader) continue;
    let msg;
    try {
      msg = reader.readMessage(m.data);
    } catch (e) {
      fail(file, `${ch.topic} message ${m.sequence} (log time ${m.logTime}): ${e.message}`);
      continue;
    }
    ++decoded;
    const type = indexed.schemasById.get(ch.schemaId).name;
    const h = msg.header;
    if (h && typeof h.seq !== "undefined") {
      const seq = BigInt(h.seq);
      const stamp = BigInt(h.stamp_ns);
      const key = `${ch.topic}|${h.frame_id}|${msg.source ?? msg.name ?? ""}`;
      const prev = last.get(key);
      if (prev && !(seq > prev.seq)) fail(file, `${ch.topic}: header.seq ${seq} after ${prev.seq}`);
      if (prev && stamp < prev.stamp) fail(file, `${ch.topic}: header.stamp_ns ${stamp} after ${prev.stamp}`);
      last.set(key, { seq, stamp });
      if (!firstSeq.has(ch.topic)) firstSeq.set(ch.topic, seq);
    }
    if (type === "pliant::common::VectorStamped" && Number(msg.data[0]) !== Number(h.seq))
      fail(file, `${ch.topic}: data[0] ${msg.data[0]} != header.seq ${h.seq}`);
    const image = spec.images.get(ch.topic);
    if (image) {
      const bad = [];
      if (msg.width !== image.width || msg.height !== image.height) bad.push(`size ${msg.width}x${msg.height}`);
      if (msg.encoding !== "bgr8" || msg.step !== image.width * 3) bad.push(`encoding ${msg.encoding} step ${msg.step}`);
      if (msg.header.frame_id !== "camera") bad.push(`frame_id '${msg.header.frame_id}'`);
      if (msg.data.length !== image.width * image.height * 3) bad.push(`${msg.data.length} bytes`);
      // The publisher's pattern: data[i] = (7 i) >> 5, data[0] = seq & 0xff.
      if (msg.data[0] !== Number(BigInt(msg.header.seq) & 0xffn) || msg.data[100] !== (700 >> 5)) bad.push("pixels");
      if (bad.length) fail(file, `${ch.topic} seq ${msg.header.seq}: ${bad.join(", ")}`);
    }
    if (type === "pliant::system::TaskResult") results.push(msg);
  }

  // Counts: indexed reader = stream reader = statistics = `pliant bag info` (= --count).
  const info = bagInfoCounts(pliant, file);
  let total = 0;
  for (const [id, ch] of indexed.channelsById) {
    const n = counts.get(id) ?? 0;
    total += n;
    const s = stream.counts.get(id) ?? 0;
    // An empty map: the statistic is not available (spec); a channel without messages may be left out.
    const per = indexed.statistics?.channelMessageCounts;
    const st = per && (per.size > 0 || indexed.statistics.messageCount === 0n) ? Number(per.get(id) ?? 0) : -1;
    const bi = info.get(ch.topic);
    if (n !== s || n !== st || n !== bi)
      fail(file, `${ch.topic}: ${n} messages (indexed), ${s} (stream), ${st} (statistics), ${bi} (pliant bag info)`);
  }
  if (info.size !== indexed.channelsById.size)
    fail(file, `${info.size} channels in pliant bag info, ${indexed.channelsById.size} in the summary`);
  if (indexed.statistics && Number(indexed.statistics.messageCount) !== total)
    fail(file, `statistics: ${indexed.statistics.messageCount} messages, read ${total}`);
  for (const [topic, n] of spec.counts) {
    const got = [...indexed.channelsById].filter(([, c]) => c.topic === topic).map(([id]) => counts.get(id) ?? 0);
    if (got.length !== 1 || got[0] !== n) fail(file, `${topic}: ${got[0] ?? "no channel,"} messages, expected ${n}`);
  }
  for (const [topic, seq] of firstSeq) {
    const ch = [...indexed.channelsById.values()].find((c) => c.topic === topic);
    const type = indexed.schemasById.get(ch.schemaId).name;
    if (type === "pliant::common::VectorStamped" && seq !== 0n)
      fail(file, `${topic}: the recording starts at seq ${seq}, not at the first sample`);
  }
  for (const r of results) if (r.success !== true) fail(file, `task result of ${r.source}: success ${r.success}`);
  console.log(
    `${file}: ${spec.compression}, ${indexed.chunkIndexes.length} chunks, ${indexed.schemasById.size} schemas, ` +
      `${indexed.channelsById.size} channels, ${total} messages, ${decoded} decoded` +
      (results.length ? `, task result success=${results.map((r) => r.success).join(",")}` : ""),
  );
  if (decoded === 0) fail(file, "no message decoded");
}

/// --cut-in-last-chunk IN OUT: IN cut in the middle of its last chunk (a recorder killed while
/// writing it); IN must have at least two chunks.
async function cutInLastChunk(input, output) {
  const bytes = new Uint8Array(readFileSync(input));
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
  };
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers: await loadDecompressHandlers() });
  const chunks = [...reader.chunkIndexes].sort((a, b) => (a.chunkStartOffset < b.chunkStartOffset ? -1 : 1));
  if (chunks.length < 2) throw new Error(`${input}: ${chunks.length} chunk(s), need 2 to cut in the last`);
  const last = chunks.at(-1);
  writeFileSync(output, bytes.subarray(0, Number(last.chunkStartOffset + last.chunkLength / 2n)));
}

if (process.argv[2] === "--cut-in-last-chunk") {
  await cutInLastChunk(process.argv[3], process.argv[4]);
  process.exit(0);
}
const { pliant, files } = parseArgs(process.argv.slice(2));
const handlers = await loadDecompressHandlers();
for (const spec of files) {
  try {
    await checkFile(pliant, spec, handlers);
  } catch (e) {
    fail(spec.path, `${e.message ?? e}`);
  }
}
for (const f of failures) console.error(`FAIL ${f}`);
console.log(failures.length ? `${failures.length} failure(s)` : `all ${files.length} files read and decoded`);
process.exit(failures.length ? 1 : 0);
