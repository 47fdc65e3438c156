#include "slung/io/log_mcap.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>

#include "slung/io/log_csv.hpp"
#include "slung/io/mcap_format.hpp"
#include "slung/model/plant.hpp"

namespace slung::io {
namespace {

using namespace mcap;  // the opcodes, the magic and the CRC (io/mcap_format.hpp)
constexpr std::size_t kChunkTarget = 1 << 20;  // bytes of records per chunk

// running CRC-32 of a string (start at 0xFFFFFFFF, finish with ~)
std::uint32_t crc_update(std::uint32_t c, const std::string& bytes) {
  return mcap::crc_update(c, reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
}
std::uint32_t crc32(const std::string& bytes) { return ~crc_update(0xFFFFFFFFU, bytes); }

// little-endian primitives (spec: "Serialization")
void u8(std::string& o, std::uint8_t v) { o.push_back(static_cast<char>(v)); }
void u16(std::string& o, std::uint16_t v) {
  for (int i = 0; i < 2; ++i) o.push_back(static_cast<char>((v >> (8 * i)) & 0xFFU));
}
void u32(std::string& o, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) o.push_back(static_cast<char>((v >> (8 * i)) & 0xFFU));
}
void u64(std::string& o, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) o.push_back(static_cast<char>((v >> (8 * i)) & 0xFFU));
}
void str(std::string& o, const std::string& s) {
  u32(o, static_cast<std::uint32_t>(s.size()));
  o += s;
}
std::string record(Op op, const std::string& content) {
  std::string r;
  r.reserve(content.size() + 9);
  u8(r, op);
  u64(r, content.size());
  r += content;
  return r;
}

// ---- schemas (JSON Schema) --------------------------------------------------------------

using nlohmann::json;

json number() { return json{{"type", "number"}}; }
json object(json properties) { return json{{"type", "object"}, {"properties", properties}}; }
json vec3() { return object({{"x", number()}, {"y", number()}, {"z", number()}}); }
json quat() { return object({{"x", number()}, {"y", number()}, {"z", number()}, {"w", number()}}); }
json color() {
  return object({{"r", number()}, {"g", number()}, {"b", number()}, {"a", number()}});
}
json time_schema() {
  return object({{"sec", json{{"type", "integer"}}}, {"nsec", json{{"type", "integer"}}}});
}
json pose_schema() { return object({{"position", vec3()}, {"orientation", quat()}}); }
json array_of(json items) { return json{{"type", "array"}, {"items", items}}; }

std::string frame_transforms_schema() {
  json transform = object({{"timestamp", time_schema()},
                           {"parent_frame_id", json{{"type", "string"}}},
                           {"child_frame_id", json{{"type", "string"}}},
                           {"translation", vec3()},
                           {"rotation", quat()}});
  json s = object({{"transforms", array_of(transform)}});
  s["title"] = "foxglove.FrameTransforms";
  return s.dump();
}

std::string scene_update_schema() {
  json sphere = object({{"pose", pose_schema()}, {"size", vec3()}, {"color", color()}});
  json cube = sphere;
  json arrow = object({{"pose", pose_schema()},
                       {"shaft_length", number()},
                       {"shaft_diameter", number()},
                       {"head_length", number()},
                       {"head_diameter", number()},
                       {"color", color()}});
  json line = object({{"type", json{{"type", "integer"}}},
                      {"pose", pose_schema()},
                      {"thickness", number()},
                      {"scale_invariant", json{{"type", "boolean"}}},
                      {"points", array_of(vec3())},
                      {"color", color()},
                      {"colors", array_of(color())},
                      {"indices", array_of(json{{"type", "integer"}})}});
  json entity = object({{"timestamp", time_schema()},
                        {"frame_id", json{{"type", "string"}}},
                        {"id", json{{"type", "string"}}},
                        {"lifetime", time_schema()},
                        {"frame_locked", json{{"type", "boolean"}}},
                        {"metadata", array_of(json{{"type", "object"}})},
                        {"arrows", array_of(arrow)},
                        {"cubes", array_of(cube)},
                        {"spheres", array_of(sphere)},
                        {"cylinders", array_of(json{{"type", "object"}})},
                        {"lines", array_of(line)},
                        {"triangles", array_of(json{{"type", "object"}})},
                        {"texts", array_of(json{{"type", "object"}})},
                        {"models", array_of(json{{"type", "object"}})}});
  json deletion = object({{"timestamp", time_schema()},
                          {"type", json{{"type", "integer"}}},
                          {"id", json{{"type", "string"}}}});
  json s = object({{"deletions", array_of(deletion)}, {"entities", array_of(entity)}});
  s["title"] = "foxglove.SceneUpdate";
  return s.dump();
}

std::string log_schema() {
  json props = json::object();
  for (const auto& c : log_columns()) {
    json p = number();
    p["description"] = c.description + " [" + c.unit + "]";
    p["type"] = json::array({"number", "null"});  // null: not a number (NaN)
    props[c.name] = p;
  }
  json s = object(props);
  s["title"] = "slung.LogRow";
  s["description"] = "one row of log.csv: the loop at control step k (docs/outputs.md)";
  return s.dump();
}

// the Schema and Channel records (ids 1..3), in the data section and again in the summary
std::string definition_records(Op op) {
  const std::string schemas[] = {log_schema(), frame_transforms_schema(), scene_update_schema()};
  std::string out;
  for (std::size_t i = 0; i < mcap_topics().size(); ++i) {
    const McapTopic& t = mcap_topics()[i];
    const auto id = static_cast<std::uint16_t>(i + 1);
    std::string r;
    u16(r, id);
    if (op == kSchema) {
      str(r, t.schema);
      str(r, "jsonschema");
      str(r, schemas[i]);
    } else {
      u16(r, id);  // the channel's schema
      str(r, t.topic);
      str(r, "json");
      u32(r, 0);  // metadata: empty map
    }
    out += record(op, r);
  }
  return out;
}

// ---- messages ----------------------------------------------------------------------------

enum Channel : std::uint16_t { kLogChannel = 1, kTfChannel = 2, kSceneChannel = 3 };
constexpr int kChannels = 3;

// JSON text, written directly (the messages are many; nlohmann builds the schemas only)
struct Text {
  std::string s;
  Text& raw(const char* t) {
    s += t;
    return *this;
  }
  Text& num(double v) {  // shortest round-trip form; NaN and infinities as null
    if (!std::isfinite(v)) return raw("null");
    char b[32];
    const auto res = std::to_chars(b, b + sizeof b, v);
    s.append(b, res.ptr);
    return *this;
  }
  Text& key(const char* k) {  // ,"k": (no comma after { or [)
    if (!s.empty() && s.back() != '{' && s.back() != '[') s += ',';
    s += '"';
    s += k;
    s += "\":";
    return *this;
  }
  Text& item() {  // a comma before the next array element
    if (!s.empty() && s.back() != '[') s += ',';
    return *this;
  }
  Text& stamp(std::uint64_t ns) {
    return raw("{\"sec\":")
        .num(static_cast<double>(ns / 1000000000ULL))
        .raw(",\"nsec\":")
        .num(static_cast<double>(ns % 1000000000ULL))
        .raw("}");
  }
  Text& xyz(const Vec3& v) {
    return raw("{\"x\":").num(v.x()).raw(",\"y\":").num(v.y()).raw(",\"z\":").num(v.z()).raw("}");
  }
  Text& xyzw(const Eigen::Quaterniond& q) {
    return raw("{\"x\":")
        .num(q.x())
        .raw(",\"y\":")
        .num(q.y())
        .raw(",\"z\":")
        .num(q.z())
        .raw(",\"w\":")
        .num(q.w())
        .raw("}");
  }
  Text& rgba(double r, double g, double b, double a) {
    return raw("{\"r\":")
        .num(r)
        .raw(",\"g\":")
        .num(g)
        .raw(",\"b\":")
        .num(b)
        .raw(",\"a\":")
        .num(a)
        .raw("}");
  }
  Text& pose(const Vec3& p, const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
    return raw("{\"position\":").xyz(p).raw(",\"orientation\":").xyzw(q).raw("}");
  }
};

struct Rgba {
  double r, g, b, a;
};

// a Foxglove SceneEntity; the primitives are filled between begin() and end()
struct Entity {
  Text& t;
  std::string arrows, cubes, spheres, lines;
  void sphere(const Vec3& p, double d, Rgba c) {
    Text x;
    x.raw("{\"pose\":")
        .pose(p)
        .raw(",\"size\":")
        .xyz(Vec3::Constant(d))
        .raw(",\"color\":")
        .rgba(c.r, c.g, c.b, c.a)
        .raw("}");
    add(spheres, x.s);
  }
  void cube(const Vec3& size, Rgba c) {
    Text x;
    x.raw("{\"pose\":")
        .pose(Vec3::Zero())
        .raw(",\"size\":")
        .xyz(size)
        .raw(",\"color\":")
        .rgba(c.r, c.g, c.b, c.a)
        .raw("}");
    add(cubes, x.s);
  }
  void arrow(const Vec3& p, const Eigen::Quaterniond& q, double shaft, double diameter, Rgba c) {
    Text x;
    x.raw("{\"pose\":")
        .pose(p, q)
        .raw(",\"shaft_length\":")
        .num(shaft)
        .raw(",\"shaft_diameter\":")
        .num(diameter)
        .raw(",\"head_length\":")
        .num(2.5 * diameter)
        .raw(",\"head_diameter\":")
        .num(2.5 * diameter)
        .raw(",\"color\":")
        .rgba(c.r, c.g, c.b, c.a)
        .raw("}");
    add(arrows, x.s);
  }
  template <typename Points>
  void line_strip(const Points& points, double thickness, Rgba c) {
    Text x;
    x.raw("{\"type\":0,\"pose\":")
        .pose(Vec3::Zero())
        .raw(",\"thickness\":")
        .num(thickness)
        .raw(",\"scale_invariant\":false,\"points\":[");
    for (const Vec3& p : points) x.item().xyz(p);
    x.raw("],\"color\":").rgba(c.r, c.g, c.b, c.a).raw(",\"colors\":[],\"indices\":[]}");
    add(lines, x.s);
  }
  static void add(std::string& list, const std::string& item) {
    if (!list.empty()) list += ',';
    list += item;
  }
  // the entity as one element of SceneUpdate.entities
  void write(std::uint64_t ns, const char* frame, const char* id, bool frame_locked) {
    t.item()
        .raw("{\"timestamp\":")
        .stamp(ns)
        .raw(",\"frame_id\":\"")
        .raw(frame)
        .raw("\",\"id\":\"")
        .raw(id)
        .raw("\",\"lifetime\":")
        .stamp(0)
        .raw(frame_locked ? ",\"frame_locked\":true" : ",\"frame_locked\":false")
        .raw(",\"metadata\":[],\"arrows\":[")
        .raw(arrows.c_str())
        .raw("],\"cubes\":[")
        .raw(cubes.c_str())
        .raw("],\"spheres\":[")
        .raw(spheres.c_str())
        .raw("],\"cylinders\":[],\"lines\":[")
        .raw(lines.c_str())
        .raw("],\"triangles\":[],\"texts\":[],\"models\":[]}");
  }
};

std::uint64_t to_ns(double t) { return static_cast<std::uint64_t>(std::llround(t * 1e9)); }

}  // namespace

const std::vector<McapTopic>& mcap_topics() {
  static const std::vector<McapTopic> topics = {
      {"/slung/log", "slung.LogRow",
       "every log.csv column of the step, by the same name (null where the value is NaN)"},
      {"/tf", "foxglove.FrameTransforms",
       "world (z up) -> ned (the simulation's NED frame) -> uav (body FRD: position, actual "
       "attitude)"},
      {"/slung/scene", "foxglove.SceneUpdate",
       "in frame ned: the load, the cable, the reference and the wind at the UAV each step; the "
       "route's waypoints and path every second"},
  };
  return topics;
}

McapLogWriter::McapLogWriter(const std::filesystem::path& file, const Config& config)
    : file_(file), data_crc_(0xFFFFFFFFU) {
  waypoints_ = config.controller.route.waypoints;
  cable_length_ = config.vehicle.system.load.length;
  arm_length_ = 0.275 * std::cbrt(config.vehicle.system.vehicle.mass / 2.5);
  put(std::string(kMagic, 8));
  std::string h;
  str(h, "");  // profile: none (JSON messages, not ROS)
  str(h, std::string("slung ") + SLUNG_VERSION);
  put(record(kHeader, h));
  put(definition_records(kSchema));
  put(definition_records(kChannel));
}

McapLogWriter::~McapLogWriter() = default;

void McapLogWriter::put(const std::string& bytes) {
  file_.write(bytes);
  offset_ += bytes.size();
  data_crc_ = crc_update(data_crc_, bytes);
}

void McapLogWriter::emit(std::uint16_t channel, std::uint64_t time_ns, const std::string& data) {
  if (chunk_.empty()) chunk_start_ = time_ns;
  chunk_end_ = time_ns;
  if (messages_ == 0) first_time_ = time_ns;
  last_time_ = time_ns;
  ++messages_;
  ++counts_[channel];
  index_[channel].entries.emplace_back(time_ns, chunk_.size());
  std::string m;
  u16(m, channel);
  u32(m, sequence_[channel]++);
  u64(m, time_ns);  // log time
  u64(m, time_ns);  // publish time
  m += data;
  chunk_ += record(kMessage, m);
  if (chunk_.size() >= kChunkTarget) flush_chunk();
}

void McapLogWriter::flush_chunk() {
  if (chunk_.empty()) return;
  ChunkInfo info{};
  info.start_time = chunk_start_;
  info.end_time = chunk_end_;
  info.offset = offset_;
  info.uncompressed_size = chunk_.size();
  std::string c;
  u64(c, chunk_start_);
  u64(c, chunk_end_);
  u64(c, chunk_.size());
  u32(c, crc32(chunk_));
  str(c, "");  // no compression
  u64(c, chunk_.size());
  c += chunk_;
  put(record(kChunk, c));
  info.length = offset_ - info.offset;
  const std::uint64_t index_start = offset_;
  for (int ch = 1; ch <= kChannels; ++ch) {
    auto& entries = index_[ch].entries;
    if (entries.empty()) continue;
    info.has[ch] = true;
    info.index_offsets[ch] = offset_;
    std::string m;
    u16(m, static_cast<std::uint16_t>(ch));
    u32(m, static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [t, off] : entries) {
      u64(m, t);
      u64(m, off);
    }
    put(record(kMessageIndex, m));
    entries.clear();
  }
  info.index_length = offset_ - index_start;
  chunks_.push_back(info);
  chunk_.clear();
}

void McapLogWriter::write(const StepRecord& r) {
  const std::uint64_t ns = to_ns(r.t);
  // /slung/log: the CSV row by column name
  values_.clear();
  log_values(r, values_);
  Text row;
  row.raw("{");
  const auto& cols = log_columns();
  for (std::size_t i = 0; i < cols.size(); ++i) row.key(cols[i].name.c_str()).num(values_[i]);
  row.raw("}");
  emit(kLogChannel, ns, row.s);

  // /tf: world (z up) -> ned -> uav. ned in world: north = +y, east = +x, down = -z, the
  // half turn about (1, 1, 0)/sqrt(2).
  const Eigen::Quaterniond world_ned(0.0, std::sqrt(0.5), std::sqrt(0.5), 0.0);  // w, x, y, z
  const Vec3& rpy = r.attitude_rpy;
  const Eigen::Quaterniond ned_uav =
      (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
       Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
          .normalized();
  Text tf;
  tf.raw("{\"transforms\":[{\"timestamp\":")
      .stamp(ns)
      .raw(",\"parent_frame_id\":\"world\",\"child_frame_id\":\"ned\",\"translation\":")
      .xyz(Vec3::Zero())
      .raw(",\"rotation\":")
      .xyzw(world_ned)
      .raw("},{\"timestamp\":")
      .stamp(ns)
      .raw(",\"parent_frame_id\":\"ned\",\"child_frame_id\":\"uav\",\"translation\":")
      .xyz(r.plant.p_N)
      .raw(",\"rotation\":")
      .xyzw(ned_uav)
      .raw("}]}");
  emit(kTfChannel, ns, tf.s);

  // /slung/scene: the vehicle (in its own frame), the load and cable, the reference, the wind
  Text scene;
  scene.raw("{\"deletions\":[],\"entities\":[");
  const double a = arm_length_;
  const Rgba frame_color{0.15, 0.15, 0.15, 1.0};
  Entity uav{scene, {}, {}, {}, {}};
  uav.cube(Vec3(2 * a, 0.06, 0.04), frame_color);
  uav.cube(Vec3(0.06, 2 * a, 0.04), frame_color);
  uav.arrow(Vec3::Zero(), Eigen::Quaterniond::Identity(), a, 0.03, {0.9, 0.2, 0.2, 1.0});  // nose
  uav.write(ns, "uav", "uav", true);
  const Vec3 load = r.plant.p_N + cable_length_ * r.plant.n_N;
  Entity load_e{scene, {}, {}, {}, {}};
  load_e.sphere(load, 0.2, {0.95, 0.6, 0.1, 1.0});
  const std::array<Vec3, 2> cable = {r.plant.p_N, load};
  load_e.line_strip(cable, 0.02, {0.3, 0.3, 0.3, 1.0});
  load_e.write(ns, "ned", "load", false);
  Entity ref{scene, {}, {}, {}, {}};
  ref.sphere(r.reference.r, 0.12, {0.1, 0.6, 0.2, 0.8});
  ref.write(ns, "ned", "reference", false);
  Entity wind{scene, {}, {}, {}, {}};
  const double speed = r.air_N.norm();
  if (speed > 1e-6)  // 0.5 m of arrow per m/s of air
    wind.arrow(r.plant.p_N, Eigen::Quaterniond::FromTwoVectors(Vec3::UnitX(), r.air_N / speed),
               0.5 * speed, 0.05, {0.2, 0.4, 0.95, 0.8});
  wind.write(ns, "ned", "wind", false);
  if (r.t >= next_route_time_ - 1e-9) {  // the route, once a second (so it survives a seek)
    next_route_time_ = r.t + 1.0;
    Entity route{scene, {}, {}, {}, {}};
    for (const Vec3& w : waypoints_) route.sphere(w, 0.25, {0.2, 0.7, 0.3, 0.6});
    if (waypoints_.size() > 1) route.line_strip(waypoints_, 0.03, {0.2, 0.7, 0.3, 0.6});
    route.write(ns, "ned", "route", false);
  }
  scene.raw("]}");
  emit(kSceneChannel, ns, scene.s);
}

void McapLogWriter::close() {
  if (!open_) return;
  open_ = false;
  flush_chunk();
  {
    std::string d;
    u32(d, ~data_crc_);
    const std::string rec = record(kDataEnd, d);
    file_.write(rec);
    offset_ += rec.size();
  }
  // summary: schemas, channels, statistics, chunk indexes; then the summary offsets
  const std::uint64_t summary_start = offset_;
  std::string summary;
  struct Group {
    Op op;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](Op op, const std::string& records) {
    groups.push_back({op, summary_start + summary.size(), records.size()});
    summary += records;
  };
  group(kSchema, definition_records(kSchema));
  group(kChannel, definition_records(kChannel));
  std::string st;
  u64(st, messages_);
  u16(st, kChannels);  // schemas
  u32(st, kChannels);  // channels
  u32(st, 0);          // attachments
  u32(st, 0);          // metadata
  u32(st, static_cast<std::uint32_t>(chunks_.size()));
  u64(st, first_time_);
  u64(st, last_time_);
  u32(st, kChannels * 10);  // channel message counts: map<uint16, uint64>
  for (int ch = 1; ch <= kChannels; ++ch) {
    u16(st, static_cast<std::uint16_t>(ch));
    u64(st, counts_[ch]);
  }
  group(kStatistics, record(kStatistics, st));
  std::string chunk_records;
  for (const ChunkInfo& c : chunks_) {
    std::string ci;
    u64(ci, c.start_time);
    u64(ci, c.end_time);
    u64(ci, c.offset);
    u64(ci, c.length);
    std::string offsets;
    for (int ch = 1; ch <= kChannels; ++ch)
      if (c.has[ch]) {
        u16(offsets, static_cast<std::uint16_t>(ch));
        u64(offsets, c.index_offsets[ch]);
      }
    u32(ci, static_cast<std::uint32_t>(offsets.size()));
    ci += offsets;
    u64(ci, c.index_length);
    str(ci, "");
    u64(ci, c.uncompressed_size);  // compressed size: stored as is
    u64(ci, c.uncompressed_size);
    chunk_records += record(kChunkIndex, ci);
  }
  if (!chunk_records.empty()) group(kChunkIndex, chunk_records);
  const std::uint64_t summary_offset_start = summary_start + summary.size();
  for (const Group& g : groups) {
    std::string so;
    u8(so, g.op);
    u64(so, g.start);
    u64(so, g.length);
    summary += record(kSummaryOffset, so);
  }
  // footer: the summary CRC covers the summary, its offsets and the footer up to the CRC
  std::string footer_head;
  u8(footer_head, kFooter);
  u64(footer_head, 20);
  u64(footer_head, summary_start);
  u64(footer_head, summary_offset_start);
  std::uint32_t crc = crc_update(0xFFFFFFFFU, summary);
  crc = ~crc_update(crc, footer_head);
  std::string tail = summary + footer_head;
  u32(tail, crc);
  tail += std::string(kMagic, 8);
  file_.write(tail);
  file_.commit();
}

}  // namespace slung::io
