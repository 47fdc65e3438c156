#pragma once
// The log as MCAP (https://mcap.dev/spec, major version 0), for Foxglove and PlotJuggler:
// chunked and indexed, uncompressed, with a summary section, every CRC written. Messages are
// JSON with JSON-schema schemas; the 3D topics use Foxglove's own schema names
// (foxglove.FrameTransforms, foxglove.SceneUpdate), so Foxglove's 3D panel shows the flight
// without set-up. Topics and frames: mcap_topics() and docs/outputs.md.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "slung/io/atomic_file.hpp"
#include "slung/sim/config.hpp"
#include "slung/sim/simulator.hpp"

namespace slung::io {

/// One MCAP channel that slung writes.
struct McapTopic {
  std::string topic;        ///< e.g. "/slung/log"
  std::string schema;       ///< schema name, e.g. "foxglove.SceneUpdate"
  std::string description;  ///< what a message holds
};

/// The channels of log.mcap, in channel-id order (ids 1, 2, ...).
const std::vector<McapTopic>& mcap_topics();

/// Writes DIR/log.mcap as records arrive, through an AtomicFile: the file appears, complete,
/// at close(); a writer destroyed without close() leaves no file. Throws WriteError.
class McapLogWriter {
 public:
  /// config gives what the 3D scene draws besides the records: the route's waypoints, the
  /// cable length and the vehicle's size.
  McapLogWriter(const std::filesystem::path& file, const Config& config);
  ~McapLogWriter();
  McapLogWriter(const McapLogWriter&) = delete;
  McapLogWriter& operator=(const McapLogWriter&) = delete;

  void write(const StepRecord& record);
  void close();

 private:
  struct ChannelIndex {
    std::vector<std::pair<std::uint64_t, std::uint64_t>> entries;  // (log time, offset in chunk)
  };
  struct ChunkInfo {
    std::uint64_t start_time, end_time, offset, length, index_offsets[8], index_length,
        uncompressed_size;
    bool has[8];
  };
  void emit(std::uint16_t channel, std::uint64_t time_ns, const std::string& json);
  void flush_chunk();
  void put(const std::string& bytes);  // into the file, counting the offset and the data CRC

  AtomicFile file_;
  bool open_ = true;
  std::uint64_t offset_ = 0;  // bytes written to the file
  std::uint32_t data_crc_;    // running CRC-32 of the data section
  std::string chunk_;         // the open chunk's records
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  ChannelIndex index_[8];
  std::vector<ChunkInfo> chunks_;
  std::uint32_t sequence_[8] = {};
  std::uint64_t counts_[8] = {};
  std::uint64_t first_time_ = 0, last_time_ = 0, messages_ = 0;
  std::vector<double> values_;  // one record's log columns
  std::vector<Vec3> waypoints_;
  double cable_length_ = 1.0, arm_length_ = 0.3;
  double next_route_time_ = 0.0;
};

}  // namespace slung::io
