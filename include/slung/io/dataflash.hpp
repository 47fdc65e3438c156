#pragma once
// ArduPilot DataFlash logs (.bin): self-describing binary messages. Each message is the header
// 0xA3 0x95, a type byte and a payload; FMT messages (type 128) define every type's length,
// name, format string and column names before it appears. The reader decodes the message
// types asked for into numbers (the format's scaled types as ArduPilot defines them: c, C,
// e, E in hundredths, L in 1e-7 degrees), and checks every other message against its FMT.
//
// The reader parses bytes (the caller reads the file) and trusts nothing: a FMT whose length
// disagrees with its format, an unknown format character, a message of a type with no FMT
// before it, or a file that is not DataFlash is refused with a DataFlashError that names the
// file, the byte offset and what was wrong. Bytes between messages that are not a header are
// skipped to the next header and reported (counted, with the first offset), and once bytes
// have been skipped a header of a type with no FMT is taken for more of them; more than 1 % of
// the file skipped is refused. A last message cut off by the end of the file is left out and
// reported. Memory is bounded by what is asked for: the message types not wanted are checked
// and dropped.

#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "slung/io/log_error.hpp"

namespace slung::io {

class DataFlashError : public LogError {
 public:
  using LogError::LogError;
};

/// One message type as its FMT defines it.
struct DataFlashFormat {
  int type = 0;
  int length = 0;  ///< the whole message, header included [bytes]
  std::string name;
  std::string format;
  std::vector<std::string> columns;
};

/// The decoded messages of one type: numbers by column (text columns as NaN) and the text
/// columns (format n, N, Z) by name.
struct DataFlashMessages {
  DataFlashFormat format;
  std::vector<std::vector<double>> rows;  ///< rows[i][j]: message i, column j
  std::map<std::string, std::vector<std::string>> text;
  /// The column's index, or -1.
  int column(const std::string& name) const;
};

struct DataFlashLog {
  std::string name;  ///< the file, for messages
  std::map<std::string, DataFlashFormat> formats;
  std::map<std::string, DataFlashMessages> messages;  ///< the types asked for that appeared
  std::size_t message_count = 0;                      ///< every complete message read
  std::size_t skipped_bytes = 0;                      ///< bytes that were not a message
  std::vector<std::string> notes;                     ///< what was skipped or cut off
};

/// Parse a DataFlash log; `wanted`: the message types to decode (empty: all). Throws
/// DataFlashError (see above).
DataFlashLog parse_dataflash(std::span<const std::uint8_t> bytes, const std::string& name,
                             const std::vector<std::string>& wanted = {});

/// The bytes a DataFlash format character occupies, or 0 if it is not one.
int dataflash_field_size(char c);

}  // namespace slung::io
