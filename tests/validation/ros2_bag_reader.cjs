// Independent reader of a ROS 2 bag (MCAP, CDR): the official MCAP TypeScript library
// (@mcap/core: McapStreamReader, every record in the order of the file, CRCs validated; zstd
// and lz4 chunks through Debian's zstd and lz4 programs) and Foxglove's CDR reader
// (@foxglove/cdr: CdrReader).
// Prints one JSON line per message of the types slung reads:
//   [topic, sec, nanosec, frame_id, child_frame_id, values...]
// Usage: node ros2_bag_reader.cjs NODE_DIR FILE
const path = require("path");
const fs = require("fs");
const { execFileSync } = require("child_process");
const nodeDir = process.argv[2];
const file = process.argv[3];
const mcap = require(path.resolve(nodeDir, "node_modules", "@mcap", "core"));
const { CdrReader } = require(path.resolve(nodeDir, "node_modules", "@foxglove", "cdr"));

const zstd = (buffer, size) => {
  const out = execFileSync("zstd", ["-d", "-c", "-q"], { input: buffer, maxBuffer: 1 << 30 });
  if (BigInt(out.length) !== size) throw new Error("zstd: size mismatch");
  return new Uint8Array(out.buffer, out.byteOffset, out.length);
};

const lz4 = (buffer, size) => {
  const out = execFileSync("lz4", ["-d", "-c", "-q"], { input: buffer, maxBuffer: 1 << 30 });
  if (BigInt(out.length) !== size) throw new Error("lz4: size mismatch");
  return new Uint8Array(out.buffer, out.byteOffset, out.length);
};

const f64s = (r, n) => Array.from({ length: n }, () => r.float64());
const header = (r) => [r.int32(), r.uint32(), r.string()];
const decoders = {
  "geometry_msgs/msg/PoseStamped": (r) => [...header(r), "", ...f64s(r, 7)],
  "geometry_msgs/msg/PoseWithCovarianceStamped": (r) => [...header(r), "", ...f64s(r, 7)],
  "geometry_msgs/msg/PointStamped": (r) => [...header(r), "", ...f64s(r, 3)],
  "geometry_msgs/msg/TransformStamped": (r) => {
    const h = header(r);
    return [...h, r.string(), ...f64s(r, 7)];
  },
  "nav_msgs/msg/Odometry": (r) => {
    const h = header(r);
    return [...h, r.string(), ...f64s(r, 7)];
  },
  "sensor_msgs/msg/Imu": (r) => {
    const h = header(r);
    const q = f64s(r, 4);
    const cov0 = r.float64();
    f64s(r, 8);
    const w = f64s(r, 3);
    f64s(r, 9);
    const a = f64s(r, 3);
    return [...h, "", ...q, cov0 !== -1 ? 1 : 0, ...w, ...a];
  },
};

const bytes = fs.readFileSync(file);
const stream = new mcap.McapStreamReader({ validateCrcs: true, decompressHandlers: { zstd, lz4 } });
stream.append(bytes);
const schemas = new Map();
const channels = new Map();
const lines = [];
let rec;
while ((rec = stream.nextRecord())) {
  if (rec.type === "Schema") schemas.set(rec.id, rec.name);
  else if (rec.type === "Channel") channels.set(rec.id, rec);
  else if (rec.type === "Message") {
    const ch = channels.get(rec.channelId);
    const decode = ch && ch.messageEncoding === "cdr" && decoders[schemas.get(ch.schemaId)];
    if (!decode) continue;
    lines.push(JSON.stringify([ch.topic, ...decode(new CdrReader(rec.data))]));
  }
}
if (!stream.done()) {
  process.stderr.write("the stream did not end\n");
  process.exit(1);
}
process.stdout.write(lines.join("\n") + "\n");
