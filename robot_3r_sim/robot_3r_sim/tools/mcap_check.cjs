// Reads MCAP files (or a live view's advertised channels) with the TypeScript stack that
// Foxglove's viewers are built on, and reports in JSON what decoded and what did not.
//
//   @mcap/core            McapIndexedReader (the summary and index, as Foxglove opens a file);
//                         McapStreamReader when the file has no usable summary
//   @mcap/support         the zstd/lz4/bz2 chunk decompressors Foxglove uses
//   @foxglove/rosmsg      parse(schema, {ros2: true}): the ros2msg schema text -> definitions
//   @foxglove/rosmsg2-serialization  MessageReader: CDR bytes -> a JavaScript object
//
// Usage (robot_3r_sim.tools.mcap_check runs it; NODE_PATH must name the node_modules folder that
// scripts/bootstrap fills):
//   node mcap_check.cjs FILE.mcap ...        one result per file
//   node mcap_check.cjs --channels IN.json   {"channels": [{topic, schemaName, schemaEncoding,
//                                            schema, messageEncoding, messages: [base64]}]}
//   node mcap_check.cjs --versions
// Output: one JSON object on stdout. Exit 0 (the report says what failed), 3 for bad usage.
"use strict";

const fs = require("fs");

const PACKAGES = ["@mcap/core", "@mcap/support", "@foxglove/rosmsg",
  "@foxglove/rosmsg2-serialization"];

function versions() {
  const out = {};
  for (const name of PACKAGES) {
    try {
      out[name] = require(`${name}/package.json`).version;
    } catch (err) {
      // Packages with an "exports" map hide package.json; find it next to the entry point.
      const main = require.resolve(name);
      const root = main.slice(0, main.lastIndexOf(`/node_modules/${name}/`) +
        `/node_modules/${name}/`.length);
      out[name] = JSON.parse(fs.readFileSync(`${root}package.json`, "utf8")).version;
    }
  }
  return out;
}

// A decoded message as plain JSON: typed arrays become arrays, 64-bit integers numbers (or
// strings when a double cannot hold them exactly).
function plain(value) {
  if (typeof value === "bigint") {
    const n = Number(value);
    return Number.isSafeInteger(n) ? n : value.toString();
  }
  if (ArrayBuffer.isView(value)) {
    return Array.from(value, plain);
  }
  if (Array.isArray(value)) {
    return value.map(plain);
  }
  if (value !== null && typeof value === "object") {
    const out = {};
    for (const [k, v] of Object.entries(value)) {
      out[k] = plain(v);
    }
    return out;
  }
  return value;
}

function firstLine(err) {
  return String(err && err.message ? err.message : err).split("\n")[0].slice(0, 300);
}

// One decoder per channel: the schema is parsed once, as Foxglove does when it subscribes.
function makeDecoder(channel, schema) {
  const { parse } = require("@foxglove/rosmsg");
  const { MessageReader } = require("@foxglove/rosmsg2-serialization");
  if (channel.messageEncoding !== "cdr") {
    throw new Error(`message encoding ${JSON.stringify(channel.messageEncoding)} is not cdr`);
  }
  if (!schema || schema.encoding !== "ros2msg") {
    throw new Error(`schema encoding ${JSON.stringify(schema && schema.encoding)} is not ros2msg`);
  }
  const text = typeof schema.data === "string" ? schema.data : new TextDecoder().decode(schema.data);
  const definitions = parse(text, { ros2: true });
  const reader = new MessageReader(definitions);
  return (data) => {
    const msg = reader.readMessage(data);
    // CDR ignores trailing bytes; more than the 3 bytes of padding to a 4-byte boundary means
    // the bytes and the schema disagree.
    const extra = data.byteLength - reader.lastReadByteLength();
    if (extra > 3) {
      throw new Error(`${extra} bytes left over after decoding ${data.byteLength}`);
    }
    return msg;
  };
}

class ChannelReport {
  constructor(channel, schema) {
    this.topic = channel.topic;
    this.schemaName = schema ? schema.name : "";
    this.schemaEncoding = schema ? schema.encoding : "";
    this.messageEncoding = channel.messageEncoding;
    this.count = 0;
    this.decoded = 0;
    this.error = null;
    this.first = undefined;
    try {
      this.decode = makeDecoder(channel, schema);
    } catch (err) {
      this.decode = null;
      this.error = `schema: ${firstLine(err)}`;
    }
  }

  add(data) {
    this.count += 1;
    if (this.decode === null) {
      return;
    }
    try {
      const msg = this.decode(data);
      this.decoded += 1;
      if (this.first === undefined) {
        this.first = plain(msg);
      }
    } catch (err) {
      if (this.error === null) {
        this.error = `message ${this.count}: ${firstLine(err)}`;
      }
    }
  }

  toJSON() {
    return { topic: this.topic, schemaName: this.schemaName, schemaEncoding: this.schemaEncoding,
      messageEncoding: this.messageEncoding, count: this.count, decoded: this.decoded,
      error: this.error, first: this.first === undefined ? null : this.first };
  }
}

function fileReadable(fd) {
  return {
    size: async () => BigInt(fs.fstatSync(fd).size),
    read: async (offset, size) => {
      const buffer = new Uint8Array(Number(size));
      const n = fs.readSync(fd, buffer, 0, buffer.length, Number(offset));
      if (n !== buffer.length) {
        throw new Error(`short read at byte ${offset}`);
      }
      return buffer;
    },
  };
}

async function readIndexed(fd, decompressHandlers) {
  const { McapIndexedReader } = require("@mcap/core");
  const reader = await McapIndexedReader.Initialize({ readable: fileReadable(fd),
    decompressHandlers });
  const reports = new Map();
  for (const [id, channel] of reader.channelsById) {
    reports.set(id, new ChannelReport(channel, reader.schemasById.get(channel.schemaId)));
  }
  for await (const message of reader.readMessages({ validateCrcs: true })) {
    reports.get(message.channelId).add(message.data);
  }
  const stats = reader.statistics;
  return { reader: "McapIndexedReader", indexed: true, reports: [...reports.values()],
    statisticsCount: stats ? Number(stats.messageCount) : null };
}

function readStreamed(path, decompressHandlers) {
  const { McapStreamReader } = require("@mcap/core");
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(fs.readFileSync(path));
  const schemas = new Map();
  const reports = new Map();
  let record;
  while ((record = reader.nextRecord()) !== undefined) {
    if (record.type === "Schema") {
      schemas.set(record.id, record);
    } else if (record.type === "Channel" && !reports.has(record.id)) {
      reports.set(record.id, new ChannelReport(record, schemas.get(record.schemaId)));
    } else if (record.type === "Message") {
      reports.get(record.channelId).add(record.data);
    }
  }
  return { reader: "McapStreamReader", indexed: false, reports: [...reports.values()],
    complete: reader.done(), statisticsCount: null };
}

async function checkFile(path, decompressHandlers) {
  const result = { file: path, fatal: null, indexedError: null };
  let fd;
  try {
    fd = fs.openSync(path, "r");
  } catch (err) {
    result.fatal = firstLine(err);
    return result;
  }
  let read;
  try {
    read = await readIndexed(fd, decompressHandlers);
  } catch (err) {
    result.indexedError = firstLine(err);
    try {
      read = readStreamed(path, decompressHandlers);
    } catch (err2) {
      result.fatal = firstLine(err2);
    }
  } finally {
    fs.closeSync(fd);
  }
  if (read) {
    Object.assign(result, read, { channels: read.reports.map((r) => r.toJSON()) });
    delete result.reports;
  }
  return result;
}

function checkChannels(inputPath) {
  const input = JSON.parse(fs.readFileSync(inputPath, "utf8"));
  const channels = input.channels.map((c) => {
    const report = new ChannelReport({ topic: c.topic, messageEncoding: c.messageEncoding },
      { name: c.schemaName, encoding: c.schemaEncoding, data: c.schema });
    for (const b64 of c.messages || []) {
      report.add(new Uint8Array(Buffer.from(b64, "base64")));
    }
    return report.toJSON();
  });
  return { file: inputPath, fatal: null, reader: "live view channels", channels };
}

async function main(argv) {
  if (argv.length === 0 || argv[0] === "--help" || argv[0] === "-h") {
    process.stdout.write("usage: node mcap_check.cjs FILE.mcap ... | --channels IN.json | --versions\n");
    return argv.length === 0 ? 3 : 0;
  }
  const out = { versions: versions(), results: [] };
  if (argv[0] === "--versions") {
    process.stdout.write(JSON.stringify(out) + "\n");
    return 0;
  }
  if (argv[0] === "--channels") {
    out.results.push(checkChannels(argv[1]));
  } else {
    const { loadDecompressHandlers } = require("@mcap/support");
    const handlers = await loadDecompressHandlers();
    for (const path of argv) {
      out.results.push(await checkFile(path, handlers));
    }
  }
  process.stdout.write(JSON.stringify(out) + "\n");
  return 0;
}

main(process.argv.slice(2)).then((code) => { process.exitCode = code; }, (err) => {
  process.stderr.write(`mcap_check.cjs: ${firstLine(err)}\n`);
  process.exitCode = 3;
});
