// The MCAP reader (io/mcap_read.hpp), the CDR decoder (io/ros2_cdr.hpp) and the MCAP part of
// the log-format role (io/flight_log_mcap.hpp) on files written byte by byte here: CDR of each
// type little- and big-endian with the alignment, chunked and unchunked, zstd, truncation at
// every byte, random bit flips, lying lengths, unknown opcodes, undeclared channels, bad
// CRCs, a decompression bomb, 10^7 tiny messages.
#include "slung/io/mcap_read.hpp"

#include <gtest/gtest.h>
#include <lz4frame.h>
#include <zstd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <iostream>
#include <numbers>
#include <random>
#include <string>

#include "slung/io/flight_log_mcap.hpp"
#include "slung/io/mcap_format.hpp"
#include "slung/io/ros2_cdr.hpp"

namespace {

using namespace slung;
using namespace slung::io;

using Bytes = std::string;

void put(Bytes& o, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) o.push_back(static_cast<char>((v >> (8 * i)) & 0xFFU));
}
Bytes str(const std::string& s) {
  Bytes o;
  put(o, s.size(), 4);
  o.append(s);
  return o;
}
Bytes rec(std::uint8_t op, const Bytes& content) {
  Bytes o;
  put(o, op, 1);
  put(o, content.size(), 8);
  o.append(content);
  return o;
}
std::uint32_t crc(const Bytes& b) {
  return ~mcap::crc_update(0xFFFFFFFFU, reinterpret_cast<const unsigned char*>(b.data()), b.size());
}
std::span<const std::uint8_t> span(const Bytes& b) {
  return {reinterpret_cast<const std::uint8_t*>(b.data()), b.size()};
}

// CDR with its encapsulation header, fields aligned from after it
struct Cdr {
  bool big = false;
  Bytes b;
  explicit Cdr(bool big_endian = false) : big(big_endian) {
    b = big ? Bytes("\x00\x00\x00\x00", 4) : Bytes("\x00\x01\x00\x00", 4);
  }
  void align(std::size_t n) {
    while ((b.size() - 4) % n) b.push_back('\0');
  }
  void uint(std::uint64_t v, int n) {
    align(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      const int k = big ? n - 1 - i : i;
      b.push_back(static_cast<char>((v >> (8 * k)) & 0xFFU));
    }
  }
  void f64(double d) {
    std::uint64_t u;
    std::memcpy(&u, &d, 8);
    uint(u, 8);
  }
  void string(const std::string& s) {
    uint(s.size() + 1, 4);
    b.append(s);
    b.push_back('\0');
  }
  void header(std::int32_t sec, std::uint32_t ns, const std::string& frame) {
    uint(static_cast<std::uint32_t>(sec), 4);
    uint(ns, 4);
    string(frame);
  }
};

Bytes pose_stamped(bool big, const std::string& frame, Vec3 p, double qx, double qy, double qz,
                   double qw, std::int32_t sec = 5, std::uint32_t ns = 250000000) {
  Cdr c(big);
  c.header(sec, ns, frame);
  for (int i = 0; i < 3; ++i) c.f64(p(i));
  for (double q : {qx, qy, qz, qw}) c.f64(q);
  return c.b;
}

Bytes imu(bool big, Vec3 w, Vec3 a, std::int32_t sec = 5, std::uint32_t ns = 0) {
  Cdr c(big);
  c.header(sec, ns, "imu");
  for (double q : {0.0, 0.0, 0.0, 1.0}) c.f64(q);
  c.f64(-1.0);  // no orientation
  for (int i = 0; i < 8; ++i) c.f64(0.0);
  for (int i = 0; i < 3; ++i) c.f64(w(i));
  for (int i = 0; i < 9; ++i) c.f64(0.0);
  for (int i = 0; i < 3; ++i) c.f64(a(i));
  for (int i = 0; i < 9; ++i) c.f64(0.0);
  return c.b;
}

// an MCAP file being written
struct Bag {
  Bytes b = Bytes(mcap::kMagic, 8);
  Bag() { b += rec(mcap::kHeader, str("ros2") + str("test")); }
  static Bytes schema(std::uint16_t id, const std::string& name) {
    Bytes c;
    put(c, id, 2);
    c += str(name) + str("ros2msg") + str("");
    return rec(mcap::kSchema, c);
  }
  static Bytes channel(std::uint16_t id, std::uint16_t schema, const std::string& topic) {
    Bytes c;
    put(c, id, 2);
    put(c, schema, 2);
    c += str(topic) + str("cdr");
    put(c, 0, 4);
    return rec(mcap::kChannel, c);
  }
  static Bytes message(std::uint16_t ch, std::uint64_t t, const Bytes& data) {
    Bytes c;
    put(c, ch, 2);
    put(c, 0, 4);
    put(c, t, 8);
    put(c, t, 8);
    return rec(mcap::kMessage, c + data);
  }
  // compression: 0 none, 1 zstd, 2 lz4
  static Bytes chunk(const Bytes& records, int compression = 0, std::int64_t lie = 0) {
    const bool zstd = compression == 1, lz4 = compression == 2;
    Bytes data = records;
    if (zstd) {
      data.resize(ZSTD_compressBound(records.size()));
      data.resize(ZSTD_compress(data.data(), data.size(), records.data(), records.size(), 3));
    } else if (lz4) {
      data.resize(LZ4F_compressFrameBound(records.size(), nullptr));
      data.resize(
          LZ4F_compressFrame(data.data(), data.size(), records.data(), records.size(), nullptr));
    }
    Bytes c;
    put(c, 0, 8);
    put(c, 0, 8);
    put(c, static_cast<std::uint64_t>(static_cast<std::int64_t>(records.size()) + lie), 8);
    put(c, crc(records), 4);
    c += str(zstd ? "zstd" : lz4 ? "lz4" : "");
    put(c, data.size(), 8);
    return rec(mcap::kChunk, c + data);
  }
  Bytes finish() const {
    Bytes o = b;
    Bytes d;
    put(d, crc(o), 4);
    o += rec(mcap::kDataEnd, d);
    Bytes f;
    put(f, 0, 8);
    put(f, 0, 8);
    put(f, 0, 4);
    o += rec(mcap::kFooter, f);
    o += Bytes(mcap::kMagic, 8);
    return o;
  }
};

// a bag: the vehicle's pose, an IMU, the payload's pose; `chunked` puts the messages in chunks
Bytes sample_bag(bool chunked, int compression = 0, int n = 40) {
  Bag g;
  Bytes defs = Bag::schema(1, "geometry_msgs/msg/PoseStamped") +
               Bag::schema(2, "sensor_msgs/msg/Imu") + Bag::channel(1, 1, "/mocap/pose") +
               Bag::channel(2, 2, "/imu") + Bag::channel(3, 1, "/payload/pose");
  Bytes msgs;
  for (int i = 0; i < n; ++i) {
    const auto ns = static_cast<std::uint32_t>(i * 10000000);
    msgs += Bag::message(1, 100 + i,
                         pose_stamped(i % 2, "world", Vec3(1, 2, 3 + 0.01 * i), 0, 0, 0, 1, 5, ns));
    msgs += Bag::message(2, 100 + i, imu(i % 3 == 0, Vec3(0.1, 0.2, 0.3), Vec3(0, 0, 9.81), 5, ns));
    msgs +=
        Bag::message(3, 100 + i, pose_stamped(false, "world", Vec3(1, 2, -1), 0, 0, 0, 1, 5, ns));
  }
  if (chunked) {
    g.b += Bag::chunk(defs + msgs.substr(0, msgs.size() / 2), compression);
    g.b += Bag::chunk(msgs.substr(msgs.size() / 2), compression);
  } else {
    g.b += defs + msgs;
  }
  return g.finish();
}

std::uint64_t count(const Bytes& b, const McapOptions& o = {}) {
  std::uint64_t n = 0;
  McapVisitor v;
  v.message = [&](const McapChannel&, const McapMessage&) { ++n; };
  read_mcap(span(b), "t.mcap", v, o);
  return n;
}

std::string error_of(const Bytes& b, const McapOptions& o = {}) {
  try {
    count(b, o);
  } catch (const McapError& e) {
    return e.what();
  }
  return "";
}

TEST(Cdr, EveryTypeLittleAndBigEndianWithTheAlignment) {
  for (bool big : {false, true})
    for (const std::string frame : {"", "a", "abc", "world", "base_link_x"}) {
      const Bytes b = pose_stamped(big, frame, Vec3(1.5, -2.25, 3e-7), 0.1, 0.2, 0.3, 0.9, -7, 99);
      const ros2::Pose p = ros2::decode_pose(ros2::Type::kPoseStamped, span(b), "x");
      EXPECT_EQ(p.header.sec, -7);
      EXPECT_EQ(p.header.nanosec, 99U);
      EXPECT_EQ(p.header.frame_id, frame);
      EXPECT_EQ(p.position, Vec3(1.5, -2.25, 3e-7));
      EXPECT_EQ(p.qx, 0.1);
      EXPECT_EQ(p.qw, 0.9);
      // TransformStamped: a second string before the doubles
      Cdr t(big);
      t.header(1, 2, frame);
      t.string("child" + frame);
      for (double x : {4.0, 5.0, 6.0, 0.0, 0.0, 0.0, 1.0}) t.f64(x);
      const ros2::Pose q = ros2::decode_pose(ros2::Type::kTransformStamped, span(t.b), "x");
      EXPECT_EQ(q.child_frame_id, "child" + frame);
      EXPECT_EQ(q.position, Vec3(4, 5, 6));
      EXPECT_EQ(q.qw, 1.0);
      // Odometry: the same order up to the pose
      const ros2::Pose o = ros2::decode_pose(ros2::Type::kOdometry, span(t.b), "x");
      EXPECT_EQ(o.position, Vec3(4, 5, 6));
      // PointStamped
      const ros2::Pose pt = ros2::decode_pose(ros2::Type::kPointStamped, span(b), "x");
      EXPECT_EQ(pt.position, Vec3(1.5, -2.25, 3e-7));
      EXPECT_FALSE(pt.has_orientation);
      const ros2::Pose pc = ros2::decode_pose(ros2::Type::kPoseWithCovarianceStamped, span(b), "x");
      EXPECT_EQ(pc.qz, 0.3);
      const Bytes u = imu(big, Vec3(0.1, 0.2, 0.3), Vec3(4, 5, 6));
      const ros2::Imu m = ros2::decode_imu(span(u), "x");
      EXPECT_EQ(m.angular_velocity, Vec3(0.1, 0.2, 0.3));
      EXPECT_EQ(m.linear_acceleration, Vec3(4, 5, 6));
      EXPECT_FALSE(m.has_orientation);
    }
  EXPECT_EQ(ros2::type_of("geometry_msgs/msg/PoseStamped"), ros2::Type::kPoseStamped);
  EXPECT_EQ(ros2::type_of("geometry_msgs/PoseStamped"), ros2::Type::kPoseStamped);
  EXPECT_EQ(ros2::type_of("nav_msgs/msg/Odometry"), ros2::Type::kOdometry);
  EXPECT_EQ(ros2::type_of("std_msgs/msg/String"), ros2::Type::kNone);
}

TEST(Cdr, RefusesWithTheOffset) {
  Bytes b = pose_stamped(false, "world", Vec3(1, 2, 3), 0, 0, 0, 1);
  // the frame_id's length runs past the end
  Bytes lie = b;
  lie[12] = '\x7f';
  try {
    ros2::decode_pose(ros2::Type::kPoseStamped, span(lie), "f.mcap: byte 9");
    FAIL();
  } catch (const McapError& e) {
    EXPECT_NE(std::string(e.what()).find("f.mcap: byte 9: CDR byte 12: header.frame_id"),
              std::string::npos)
        << e.what();
  }
  Bytes kind = b;
  kind[1] = '\x03';  // PL_CDR
  EXPECT_THROW(ros2::decode_pose(ros2::Type::kPoseStamped, span(kind), "x"), McapError);
  kind[1] = '\x01';
  kind[0] = '\x01';
  EXPECT_THROW(ros2::decode_pose(ros2::Type::kPoseStamped, span(kind), "x"), McapError);
  EXPECT_THROW(ros2::decode_pose(ros2::Type::kPoseStamped, span(b.substr(0, 3)), "x"), McapError);
  for (std::size_t n = 0; n < b.size(); ++n)  // every truncation of a message refused
    EXPECT_THROW(ros2::decode_pose(ros2::Type::kPoseStamped, span(b.substr(0, n)), "x"), McapError);
  const Bytes u = imu(false, Vec3::Zero(), Vec3::Zero());
  for (std::size_t n = 0; n < u.size(); ++n)
    EXPECT_THROW(ros2::decode_imu(span(u.substr(0, n)), "x"), McapError);
}

TEST(McapRead, ChunkedUnchunkedZstdAndLz4ReadTheSame) {
  for (int mode = 0; mode < 4; ++mode) {
    const Bytes b = sample_bag(mode > 0, mode - 1);
    std::vector<std::string> topics;
    std::vector<double> z;
    McapVisitor v;
    v.channel = [&](const McapChannel& c) { topics.push_back(c.topic + " " + c.schema_name); };
    v.message = [&](const McapChannel& c, const McapMessage& m) {
      if (c.id == 1)
        z.push_back(ros2::decode_pose(ros2::Type::kPoseStamped, m.data, "x").position.z());
    };
    const McapSummary s = read_mcap(span(b), "t.mcap", v);
    EXPECT_TRUE(s.complete);
    EXPECT_EQ(s.profile, "ros2");
    EXPECT_EQ(s.messages, 120U);
    EXPECT_EQ(s.chunks, mode > 0 ? 2U : 0U);
    ASSERT_EQ(topics.size(), 3U);
    EXPECT_EQ(topics[0], "/mocap/pose geometry_msgs/msg/PoseStamped");
    ASSERT_EQ(z.size(), 40U);
    EXPECT_EQ(z[39], 3 + 0.01 * 39);
    EXPECT_TRUE(s.notes.empty());
  }
}

TEST(McapRead, TruncationAtEveryByteReadsUpToTheCutOrRefuses) {
  for (bool chunked : {false, true}) {
    const Bytes b = sample_bag(chunked, 0, 8);
    for (std::size_t n = 0; n < b.size(); ++n) {
      const Bytes cut = b.substr(0, n);
      try {
        std::uint64_t got = 0;
        McapVisitor v;
        v.message = [&](const McapChannel&, const McapMessage&) { ++got; };
        const McapSummary s = read_mcap(span(cut), "cut.mcap", v);
        EXPECT_LE(got, 24U);
        EXPECT_FALSE(s.complete) << n;
        EXPECT_FALSE(s.notes.empty()) << n;
      } catch (const McapError& e) {
        EXPECT_EQ(std::string(e.what()).rfind("cut.mcap: byte ", 0), 0U) << e.what();
      }
    }
  }
}

TEST(McapRead, RandomBitFlipsRefuseOrRead) {
  std::mt19937 rng(2024);
  int refused = 0;
  for (int k = 0; k < 2000; ++k) {
    Bytes b = sample_bag(k % 2 == 0, (k / 2) % 3, 6);
    const int flips = 1 + static_cast<int>(rng() % 3);
    for (int f = 0; f < flips; ++f) b[rng() % b.size()] ^= static_cast<char>(1U << (rng() % 8));
    try {
      flight_series_from_mcap(span(b), "flip.mcap");
    } catch (const McapError& e) {
      ++refused;
      EXPECT_EQ(std::string(e.what()).rfind("flip.mcap", 0), 0U) << e.what();
    }
  }
  EXPECT_GT(refused, 100);
}

TEST(McapRead, LyingLengthsAndCrcsAreRefusedWithTheOffset) {
  // a string length in a Channel record past the record's end
  {
    Bag g;
    Bytes c = Bag::channel(1, 0, "/x");
    c[9 + 4] = '\x40';  // the topic's length
    g.b += c;
    const std::string e = error_of(g.finish());
    EXPECT_NE(e.find("t.mcap: byte "), std::string::npos) << e;
    EXPECT_NE(e.find("Channel record: the topic of"), std::string::npos) << e;
  }
  // a record inside a chunk longer than the chunk
  {
    Bag g;
    Bytes inner = Bag::channel(1, 0, "/x");
    inner[1] = '\x50';
    g.b += Bag::chunk(inner);
    EXPECT_NE(error_of(g.finish()).find("runs past the chunk's end"), std::string::npos);
  }
  // a chunk whose declared uncompressed size lies (uncompressed, zstd, lz4; both ways)
  for (int compression : {0, 1, 2})
    for (int lie : {-1, 1}) {
      Bag g;
      g.b += Bag::chunk(Bag::channel(1, 0, "/x"), compression, lie);
      const std::string e = error_of(g.finish());
      EXPECT_EQ(e.rfind("t.mcap: byte ", 0), 0U) << e;
      EXPECT_NE(e.find(": Chunk record: "), std::string::npos) << compression << lie << e;
    }
  // a cut lz4 frame
  {
    Bytes lz = Bag::chunk(Bag::channel(1, 0, "/x"), 2);
    Bag g;
    const std::size_t cut = 5;
    lz = lz.substr(0, lz.size() - cut);
    // the record's and the records' lengths told the cut
    Bytes len;
    put(len, lz.size() - 9, 8);
    lz.replace(1, 8, len);
    Bytes rl;
    put(rl, lz.size() - 9 - 43, 8);  // after 8 + 8 + 8 + 4 + (4 + 3 "lz4") + 8 bytes
    lz.replace(9 + 35, 8, rl);
    g.b += lz;
    EXPECT_NE(error_of(g.finish()).find("lz4"), std::string::npos);
  }
  // a bad chunk CRC, a bad data section CRC
  {
    Bag g;
    Bytes ch = Bag::chunk(Bag::channel(1, 0, "/x"));
    ch[9 + 24] ^= 1;
    g.b += ch;
    EXPECT_NE(error_of(g.finish()).find("CRC"), std::string::npos);
    McapOptions o;
    o.check_crcs = false;
    EXPECT_EQ(error_of(g.finish(), o), "");
  }
  {
    Bytes b = sample_bag(false, false, 2);
    const std::size_t data_end = b.size() - 8 - 29 - 13;
    ASSERT_EQ(b[data_end], static_cast<char>(mcap::kDataEnd));
    b[data_end + 9] ^= 1;
    EXPECT_NE(error_of(b).find("data section's CRC"), std::string::npos);
  }
  // the chunk's records length disagreeing with its record
  {
    Bag g;
    Bytes ch = Bag::chunk(Bag::channel(1, 0, "/x"));
    ch[9 + 8 + 8 + 8 + 4 + 4] = 1;
    g.b += ch;
    EXPECT_NE(error_of(g.finish()).find("records length"), std::string::npos);
  }
  // bytes after the closing magic; a first record that is not a Header
  EXPECT_NE(error_of(sample_bag(false) + "x").find("after the closing magic"), std::string::npos);
  EXPECT_NE(error_of(Bytes(mcap::kMagic, 8) + Bag::channel(1, 0, "/x")).find("not a Header"),
            std::string::npos);
  EXPECT_NE(error_of("not an mcap file").find("not an MCAP file"), std::string::npos);
}

TEST(McapRead, UnknownOpcodesAreSkippedAndCounted) {
  Bag g;
  g.b += rec(0x42, "whatever");
  g.b += Bag::channel(1, 0, "/x");
  g.b += Bag::chunk(rec(0x80, "user") + Bag::message(1, 1, ""));
  g.b += rec(0xFF, "");
  McapVisitor v;
  const McapSummary s = read_mcap(span(g.finish()), "t.mcap", v);
  EXPECT_EQ(s.unknown_records, 3U);
  EXPECT_EQ(s.messages, 1U);
  ASSERT_EQ(s.notes.size(), 1U);
  EXPECT_NE(s.notes[0].find("unknown opcode 0x42 skipped"), std::string::npos);
}

TEST(McapRead, AMessageOnAnUndeclaredChannelIsRefused) {
  Bag g;
  g.b += Bag::channel(1, 0, "/x");
  g.b += Bag::message(2, 1, "");
  const std::string e = error_of(g.finish());
  EXPECT_NE(e.find("t.mcap: byte 63: Message record on channel 2, not declared before it"),
            std::string::npos)
      << e;
  Bag h;  // a channel naming a schema never declared
  h.b += Bag::channel(1, 9, "/x");
  EXPECT_NE(error_of(h.finish()).find("names schema 9"), std::string::npos);
  Bag r;  // a channel redefined differently
  r.b += Bag::channel(1, 0, "/x") + Bag::channel(1, 0, "/y");
  EXPECT_NE(error_of(r.finish()).find("redefined differently"), std::string::npos);
}

TEST(McapRead, ManySmallBombsAreRefusedByTheirSum) {
  // chunks of about 1 MiB each (under the chunk cap) of empty records of an unknown opcode
  // (each skipped, as the spec says), 40 of them in a few hundred KB: the file may decompress
  // to 32 times its size (at least the chunk cap), not more
  Bytes records;
  while (records.size() < (1U << 20)) records += Bytes("\x80", 1) + Bytes(8, '\0');
  for (int compression : {1, 2}) {
    Bag g;
    for (int i = 0; i < 40; ++i) g.b += Bag::chunk(records, compression);
    McapOptions o;
    o.max_chunk_bytes = 2U << 20;
    const Bytes b = g.finish();
    ASSERT_LT(b.size() * 32, 40U << 20);  // the sum is past 32 times the file
    const std::string e = error_of(b, o);
    EXPECT_NE(e.find("times the file's size (a decompression bomb?)"), std::string::npos)
        << compression << ": " << e;
  }
}

TEST(McapRead, ADecompressionBombIsRefusedSayingSo) {
  // 64 MiB of zeros in a few KB of zstd or lz4, against a cap of 1 MiB; and a declared size
  // past any
  Bytes zeros(64U << 20, '\0');
  for (int compression : {1, 2}) {
    Bag g;
    g.b += Bag::chunk(zeros, compression);
    McapOptions o;
    o.max_chunk_bytes = 1U << 20;
    const Bytes b = g.finish();
    EXPECT_LT(b.size(), 400000U);
    EXPECT_NE(error_of(b, o).find("more than the cap of 1048576 (a decompression bomb?)"),
              std::string::npos);
  }
  Bag h;
  Bytes c;
  put(c, 0, 8);
  put(c, 0, 8);
  put(c, ~0ULL, 8);  // 2^64 - 1 bytes uncompressed
  put(c, 0, 4);
  c += str("zstd");
  put(c, 4, 8);
  c += "abcd";
  h.b += rec(mcap::kChunk, c);
  EXPECT_NE(error_of(h.finish()).find("decompression bomb"), std::string::npos);
  Bag l;  // a compression not read is refused, saying so
  Bytes d;
  put(d, 0, 8);
  put(d, 0, 8);
  put(d, 4, 8);
  put(d, 0, 4);
  d += str("brotli");
  put(d, 4, 8);
  d += "abcd";
  l.b += rec(mcap::kChunk, d);
  EXPECT_NE(error_of(l.finish()).find("compression 'brotli' is not read"), std::string::npos);
}

TEST(McapRead, TenMillionTinyMessages) {
  // ten zstd chunks of a million empty messages each: read one chunk (31 MB) at a time
  Bytes one;
  one.reserve(31U << 20);
  for (int i = 0; i < 1000000; ++i) one += Bag::message(1, static_cast<std::uint64_t>(i), "");
  Bag g;
  g.b += Bag::channel(1, 0, "/tiny");
  const Bytes chunk = Bag::chunk(one, 1);
  for (int k = 0; k < 10; ++k) g.b += chunk;
  const Bytes b = g.finish();
  std::uint64_t n = 0, sum = 0;
  McapVisitor v;
  v.message = [&](const McapChannel&, const McapMessage& m) {
    ++n;
    sum += m.log_time;
  };
  const auto start = std::chrono::steady_clock::now();
  const McapSummary s = read_mcap(span(b), "tiny.mcap", v);
  const std::chrono::duration<double> took = std::chrono::steady_clock::now() - start;
  std::cout << "10^7 messages (" << b.size() << " bytes of zstd chunks) read in " << took.count()
            << " s\n";  // said, not asserted
  EXPECT_EQ(n, 10000000U);
  EXPECT_EQ(s.messages, 10000000U);
  EXPECT_EQ(sum, 10ULL * (999999ULL * 1000000ULL / 2));
}

TEST(FlightLogMcap, FramesTopicsAndStamps) {
  // the vehicle: body x (FLU) towards east, at ENU (1, 2, 3); the payload 4 m below it; an IMU
  // at rest (+9.81 up in FLU)
  Bag g;
  g.b += Bag::schema(1, "geometry_msgs/msg/PoseStamped") + Bag::schema(2, "sensor_msgs/msg/Imu") +
         Bag::schema(3, "geometry_msgs/msg/PointStamped");
  g.b += Bag::channel(1, 3, "/payload/point") + Bag::channel(2, 1, "/vrpn/uav/pose") +
         Bag::channel(3, 2, "/imu/data") + Bag::channel(4, 1, "/other/pose");
  for (int i = 0; i < 200; ++i) {
    const auto ns = static_cast<std::uint32_t>(i * 5000000);
    g.b += Bag::message(2, 7000000000ULL + ns,
                        pose_stamped(false, "w", Vec3(1, 2, 3), 0, 0, 0, 1, 7, ns));
    Cdr p;
    p.header(7, ns, "w");
    for (double x : {1.0, 2.0, -1.0}) p.f64(x);
    g.b += Bag::message(1, 0, p.b);
    g.b += Bag::message(3, 7000000000ULL + ns,
                        imu(false, Vec3(0.1, 0.2, 0.3), Vec3(0, 0, 9.81), 0, 0));
    g.b += Bag::message(4, 0, pose_stamped(false, "w", Vec3(9, 9, 9), 0, 0, 0, 1, 7, ns));
  }
  const Bytes b = g.finish();
  const FlightSeries s = flight_series_from_mcap(span(b), "lab.mcap");
  EXPECT_EQ(s.format, "MCAP (ROS 2 bag)");
  ASSERT_EQ(s.attitude.size(), 200U);
  EXPECT_NEAR(s.attitude[0].rpy.z(), std::numbers::pi / 2, 1e-12);  // yaw: east
  EXPECT_NEAR(s.attitude[0].rpy.x(), 0.0, 1e-12);
  EXPECT_NEAR(s.attitude[0].rpy.y(), 0.0, 1e-12);
  ASSERT_EQ(s.imu.size(), 200U);
  EXPECT_TRUE(s.imu[0].specific_force_B.isApprox(Vec3(0, 0, -9.81)));
  EXPECT_TRUE(s.imu[0].rate_B.isApprox(Vec3(0.1, -0.2, -0.3)));
  EXPECT_TRUE(s.position_N.empty());  // an IMU: no pseudo-IMU
  ASSERT_EQ(s.payload.size(), 200U);
  EXPECT_TRUE(s.payload[5].relative_N.isApprox(Vec3(0, 0, 4)));  // 4 m below (NED down)
  EXPECT_NEAR(s.payload[5].t, 0.025, 1e-12);                     // from the first stamp
  bool fallback = false, topics = false;
  for (const std::string& n : s.notes) {
    fallback =
        fallback || n.find("200 messages with a zero header stamp timed by their log time") !=
                        std::string::npos;
    topics = topics || n == "topics: vehicle /vrpn/uav/pose, IMU /imu/data, payload /payload/point";
  }
  EXPECT_TRUE(fallback);
  EXPECT_TRUE(topics);
  // named topics: the other pose as the vehicle, no IMU found under a wrong name
  Ros2Topics t;
  t.vehicle = "/other/pose";
  const FlightSeries o = flight_series_from_mcap(span(b), "lab.mcap", t);
  EXPECT_TRUE(o.payload[5].relative_N.isApprox(Vec3(2 - 9, 1 - 9, 1 + 9)));
  t.imu = "/nope";
  EXPECT_THROW(flight_series_from_mcap(span(b), "lab.mcap", t), McapError);
  // the role: recognized by the magic
  const LogReader r = mcap_log_reader();
  EXPECT_TRUE(r.recognizes(span(b)));
  EXPECT_FALSE(r.recognizes(span(Bytes("\xA3\x95", 2))));
}

}  // namespace
