#pragma once
// An MCAP reader (https://mcap.dev/spec, major version 0) over a file's bytes: every record
// read in the order of the file, not through the summary, so a file cut short reads up to
// the cut. Chunks are checked (their CRC where non-zero, their sizes) and opened one at a
// time, uncompressed, zstd or lz4 (an LZ4 frame), into one buffer of at most
// McapOptions::max_chunk_bytes. Nothing in the file is trusted: a record running past its
// chunk or past the end of a record it sits in, a chunk whose data is not its declared
// size, a bad CRC, a message on a channel not declared before it, a schema or channel
// redefined differently: McapError naming the file, the byte offset and what was wrong.
// Unknown opcodes are skipped and counted (the spec's rule); a file cut short, or one whose
// summary is missing, is read up to the cut and said in the notes.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "slung/io/log_error.hpp"

namespace slung::io {

/// A malformed MCAP file: the message names the file, the byte offset and what was wrong.
class McapError : public LogError {
 public:
  using LogError::LogError;
};

struct McapSchema {
  std::uint16_t id = 0;
  std::string name;                    ///< e.g. "geometry_msgs/msg/PoseStamped"
  std::string encoding;                ///< e.g. "ros2msg", "jsonschema"
  std::span<const std::uint8_t> data;  ///< the definition (valid during the callback)
};

struct McapChannel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  ///< 0: no schema
  std::string topic;
  std::string message_encoding;  ///< e.g. "cdr", "json"
  std::string schema_name;       ///< of its schema ("" without one)
  std::string schema_encoding;
};

struct McapMessage {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;          ///< [ns]
  std::uint64_t publish_time = 0;      ///< [ns]
  std::span<const std::uint8_t> data;  ///< valid during the callback only
  std::uint64_t offset = 0;            ///< of the record: in the file, or in its chunk's data
  bool in_chunk = false;  ///< offset counts in the uncompressed data of the chunk at chunk_offset
  std::uint64_t chunk_offset = 0;
};

struct McapOptions {
  /// the most a chunk may declare uncompressed [bytes] (a decompression bomb is refused)
  std::uint64_t max_chunk_bytes = 256ULL << 20;
  /// the most all the compressed chunks may decompress to together, as a multiple of the
  /// file's size (at least max_chunk_bytes): what a small file can make the reader decode and
  /// hold is bounded (zstd and lz4 reach 3-10x on a robot's logs)
  std::uint64_t max_expansion = 32;
  /// check each chunk's CRC (where non-zero) and the data section's (DataEnd, where non-zero)
  bool check_crcs = true;
};

/// What read_mcap() saw.
struct McapSummary {
  std::string profile;  ///< the Header's ("ros2" for rosbag2)
  std::string library;
  std::uint64_t messages = 0, chunks = 0, records = 0;
  std::uint64_t unknown_records = 0;                          ///< skipped (unknown opcodes)
  std::vector<std::pair<std::string, std::string>> metadata;  ///< "name.key", value
  bool complete = false;           ///< the footer and the closing magic were read
  std::vector<std::string> notes;  ///< what was skipped or missing
};

/// Callbacks: a channel when it is declared (with its schema's name), each message on a
/// declared channel in the order of the file.
struct McapVisitor {
  std::function<void(const McapChannel&)> channel;
  std::function<void(const McapSchema&)> schema;
  std::function<void(const McapChannel&, const McapMessage&)> message;
};

/// true when the bytes start with the MCAP magic.
bool is_mcap(std::span<const std::uint8_t> bytes);

/// Read every record of an MCAP file's bytes (`name` names it in messages); McapError when
/// malformed.
McapSummary read_mcap(std::span<const std::uint8_t> bytes, const std::string& name,
                      const McapVisitor& visitor, const McapOptions& options = {});

}  // namespace slung::io
