#pragma once
// The per-control-step log, DIR/log.csv: one row per StepRecord, columns documented in
// log_columns() and docs/outputs.md.

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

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

/// Buffered CSV writer. Throws std::runtime_error if the file cannot be opened or written.
class CsvLogWriter {
 public:
  explicit CsvLogWriter(const std::filesystem::path& file);
  ~CsvLogWriter();
  CsvLogWriter(const CsvLogWriter&) = delete;
  CsvLogWriter& operator=(const CsvLogWriter&) = delete;

  void write(const StepRecord& record);
  void close();

 private:
  std::FILE* file_ = nullptr;
  std::filesystem::path path_;
  std::string buffer_;
};

}  // namespace slung::io
