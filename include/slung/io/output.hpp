#pragma once
// What slung's jobs write and where: the output error, log formats and their size on disk,
// safe folder names, the output directory's checks, the MATLAB log, the version.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "slung/io/atomic_file.hpp"
#include "slung/io/printable.hpp"
#include "slung/sim/scenario.hpp"
#include "slung/sim/simulator.hpp"

namespace slung::io {

/// Output files could not be written. what() is one line.
class OutputError : public std::runtime_error {
 public:
  /// what() is `what` with its control characters escaped (io/printable.hpp)
  explicit OutputError(const std::string& what) : std::runtime_error(printable(what)) {}
};

/// Log formats of `slung run --format`: any of log.csv, log.mat, log.mcap.
struct LogFormat {
  bool csv = true, mat = false, mcap = false;
  /// "csv,mcap" (a comma list of csv, mat, mcap; "both" = csv,mat), as the file names.
  std::string files() const;
};

/// Parse --format: a comma list of csv, mat and mcap, or "both" (csv and mat). Throws
/// ScenarioError naming the text and the choices; OutputError for mat without libmatio.
LogFormat parse_log_format(const std::string& text);

/// A scenario name as one safe folder name: characters other than letters, digits, '.', '_',
/// '-' and '+' become '_', and "", "." and ".." become "_" (so outputs stay under --out).
std::string safe_file_name(const std::string& name);

/// Create `dir` (and parents) and check that a file can be written there; throws OutputError.
void prepare_output_directory(const std::filesystem::path& dir);

/// About how many bytes the run's log files take on disk, an upper estimate: rows x columns
/// x the bytes a value takes in each format, as measured on the shipped scenarios (csv at
/// most 16, mat 8; mcap 5.1 kB a row and the route's waypoints once a second).
double estimated_log_bytes(const Scenario& scenario, LogFormat format);

/// Check the logs of `runs` runs of the scenario against the disk before anything is
/// written: a warning (returned, "" if none) when they take over 1 GiB or half the space
/// free under dir, OutputError when one log would not fit in that space.
std::string check_log_size(const Scenario& scenario, LogFormat format,
                           const std::filesystem::path& dir, std::size_t runs = 1);

/// Write the log as a MATLAB v5 .mat file, one double column vector per log column
/// (names as in log.csv). Throws OutputError; false if slung was built without matio.
bool write_mat_log(const std::filesystem::path& file, const std::vector<StepRecord>& records);

/// True when slung was built with MATLAB export (libmatio).
bool mat_export_available();

/// The library version ("0.1.0").
const char* version();

}  // namespace slung::io
