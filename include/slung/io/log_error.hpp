#pragma once
// The one error type of every flight-log reader (DataFlash, tlog, ULog, MCAP, CSV): a file it
// cannot read. Its message names the file, the byte offset or row, and what was wrong. Python
// raises it as slung.LogError.

#include <stdexcept>

namespace slung::io {

class LogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace slung::io
