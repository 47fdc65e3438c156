// Independent reader of slung's log.mcap: the official MCAP TypeScript library (@mcap/core,
// npm) reads the file through its index (McapIndexedReader: checks the summary CRC and each
// chunk's CRC) and again as a stream (McapStreamReader); prints what it read as JSON.
// Usage: node mcap_reader.cjs NODE_DIR FILE
const path = require("path");
const fs = require("fs");
const nodeDir = process.argv[2];
const file = process.argv[3];
const mcap = require(path.resolve(nodeDir, "node_modules", "@mcap", "core"));
const { crc32 } = require(path.resolve(nodeDir, "node_modules", "@foxglove", "crc"));

async function main() {
  const bytes = fs.readFileSync(file);
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, length) =>
      new Uint8Array(bytes.buffer, bytes.byteOffset + Number(offset), Number(length)),
  };
  const reader = await mcap.McapIndexedReader.Initialize({ readable });
  const out = {
    header: reader.header,
    schemas: [...reader.schemasById.values()].map((s) => ({ id: s.id, name: s.name, encoding: s.encoding })),
    channels: [...reader.channelsById.values()].map((c) => ({
      id: c.id, topic: c.topic, schemaId: c.schemaId, messageEncoding: c.messageEncoding })),
    statistics: reader.statistics && {
      messageCount: Number(reader.statistics.messageCount),
      chunkCount: reader.statistics.chunkCount,
      channelMessageCounts: Object.fromEntries(
        [...reader.statistics.channelMessageCounts].map(([k, v]) => [k, Number(v)])),
    },
    chunkIndexes: reader.chunkIndexes.length,
    indexed: {},
    first: {},
    rows: [],
  };
  const decoder = new TextDecoder();
  const topicOf = new Map([...reader.channelsById.values()].map((c) => [c.id, c.topic]));
  let lastTime = -1n;
  let ordered = true;
  for await (const m of reader.readMessages()) {
    const topic = topicOf.get(m.channelId);
    out.indexed[topic] = (out.indexed[topic] || 0) + 1;
    if (m.logTime < lastTime) ordered = false;
    lastTime = m.logTime;
    const msg = JSON.parse(decoder.decode(m.data));
    if (!(topic in out.first)) out.first[topic] = msg;
    // every 100th log row, with its log time, for the value check against log.csv
    if (topic === "/slung/log" && out.indexed[topic] % 100 === 1)
      out.rows.push({ logTime: Number(m.logTime), row: msg });
    if (topic === "/tf" && out.indexed[topic] % 100 === 1)
      (out.tf = out.tf || []).push({ logTime: Number(m.logTime), msg });
    if (topic === "/slung/scene" && out.indexed[topic] % 100 === 1)
      (out.scene = out.scene || []).push({ logTime: Number(m.logTime), msg });
  }
  out.ordered = ordered;
  // the same file as a stream: every record, with chunk CRCs validated
  const stream = new mcap.McapStreamReader({ validateCrcs: true });
  stream.append(bytes);
  const counts = {};
  let rec;
  let dataEnd = null;
  while ((rec = stream.nextRecord())) {
    counts[rec.type] = (counts[rec.type] || 0) + 1;
    if (rec.type === "DataEnd") dataEnd = rec.dataSectionCrc;
  }
  out.streamRecords = counts;
  out.streamDone = stream.done();
  // the data section's CRC: every byte before the DataEnd record
  const dataEndOffset = Number(reader.footer.summaryStart) - (1 + 8 + 4);
  out.dataSectionCrcOk = dataEnd === crc32(bytes.subarray(0, dataEndOffset));
  process.stdout.write(JSON.stringify(out));
}
main().catch((e) => {
  process.stderr.write(String(e && e.stack || e) + "\n");
  process.exit(1);
});
