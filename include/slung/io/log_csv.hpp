#pragma once
// The per-control-step log, DIR/log.csv: one row per StepRecord, columns documented in
// log_columns() and docs/outputs.md.

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "slung/io/atomic_file.hpp"
#include "slung/sim/simulator.hpp"

namespace slung::io {

struct ColumnInfo {
  std::string name;  ///< header text, unit as suffix (p_n_m = north position in metres)
  std::string unit;
  std::string description;
};

/// The log's columns in order.
const std::vector<ColumnInfo>& log_columns();

/// The values of one record, one per column of log_columns(), appended to `out`.
void log_values(const StepRecord& record, std::vector<double>& out);

/// Buffered CSV writer into an AtomicFile: the log appears, complete, at close(); a writer
/// destroyed without close() leaves no file. Throws WriteError naming the file and reason.
class CsvLogWriter {
 public:
  explicit CsvLogWriter(const std::filesystem::path& file);
  ~CsvLogWriter();
  CsvLogWriter(const CsvLogWriter&) = delete;
  CsvLogWriter& operator=(const CsvLogWriter&) = delete;

  void write(const StepRecord& record);
  void close();

 private:
  AtomicFile file_;
  bool open_ = true;
  std::string buffer_;
};

}  // namespace slung::io
