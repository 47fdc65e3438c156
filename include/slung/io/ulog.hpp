#pragma once
// PX4 ULog logs (.ulg), read from the format's specification (docs.px4.io, "ULog File
// Format"): a 16-byte header (the magic "ULog" 01 12 35, a version, the start time [us]),
// then messages, each a 3-byte header (uint16 size of what follows, uint8 type) and its body,
// all little-endian. The definitions section holds the flag bits (B, first), the formats (F:
// "name:type field;..." with fixed arrays "float[4] q", nested formats by name and padding
// fields "_padding*"), information (I, and M in parts), parameters (P: int32_t or float) and
// their defaults (Q); the data section begins at the first subscription (A: msg_id -> format,
// multi_id) and holds the data (D: msg_id, the format's bytes), logged strings (L, C tagged),
// sync markers (S), dropouts (O: milliseconds lost), unsubscriptions (R) and more I, M, P, Q.
//
// The reader decodes the topics asked for (by name and multi_id) into numbers, one column per
// scalar: arrays as q[0]..q[3], nested formats flattened as a.b, char arrays as text; padding
// is left out. Every other data message is checked (a subscribed msg_id, the size of its
// format) and dropped, so memory is bounded by what is asked for.
//
// It parses bytes (the caller maps the file) and trusts nothing: a wrong magic, a version or
// an incompatible flag bit it does not know (the appended-data bit excepted), a format with
// an unknown or undefined type, a recursive nested format, a duplicate field, a declared size
// beyond any message, a message too short for its type, a data message whose size disagrees
// with its format, a msg_id never subscribed (or removed), a subscription of an unknown
// format: all refused with a UlogError naming the file, the byte offset and what was wrong.
// Unknown message types are skipped by their size and reported; a last message cut off by the
// end of the file (or by the start of appended data) is left out and reported; dropouts are
// counted with their durations. Every message costs constant work.

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "slung/io/log_error.hpp"

namespace slung::io {

class UlogError : public LogError {
 public:
  using LogError::LogError;
};

/// One field of a format as its F message declares it.
struct UlogField {
  std::string type;  ///< "float", "uint64_t", or a nested format's name
  std::string name;
  int array = 0;  ///< the declared length of a fixed array; 0: a scalar
};

/// A format (F message): the message's name and its fields.
struct UlogFormat {
  std::string name;
  std::vector<UlogField> fields;
};

/// The decoded messages of one subscription (topic and multi_id): numbers by column, one
/// row per data message, and the char fields as text.
struct UlogTopic {
  std::string name;
  int multi_id = 0;
  std::vector<std::string> columns;            ///< "timestamp", "q[0]", "a.b" (numeric fields)
  std::vector<double> values;                  ///< row-major: values[row * columns.size() + col]
  std::vector<std::string> text_columns;       ///< the char fields
  std::vector<std::vector<std::string>> text;  ///< text[col][row]
  std::size_t rows() const { return columns.empty() ? 0 : values.size() / columns.size(); }
  double at(std::size_t row, std::size_t col) const { return values[row * columns.size() + col]; }
  /// The column's index, or -1.
  int column(const std::string& column_name) const;
};

/// A dropout (O message): data the logger could not write.
struct UlogDropout {
  std::size_t offset = 0;  ///< of the message in the file [bytes]
  double after_t = 0.0;    ///< the last data timestamp before it [s] (0: none yet)
  double duration = 0.0;   ///< [s]
};

/// A logged string (L, or C tagged).
struct UlogString {
  int level = 0;   ///< '0' (emergency) .. '7' (debug) as the digit's value, 0..7
  double t = 0.0;  ///< [s]
  std::string text;
  int tag = -1;  ///< C messages' tag; -1 for L
};

struct UlogSubscription {
  int msg_id = 0;
  int multi_id = 0;
  std::string name;
  std::size_t offset = 0;  ///< of its A message [bytes]
};

/// A topic to decode: its name and multi_id (-1: every instance).
struct UlogWanted {
  std::string name;
  int multi_id = 0;
  /// the columns to keep ("timestamp", "q[0]", ...; text fields too); empty: every one. What
  /// a topic costs is then what the reader uses, not what the file's format declares
  std::vector<std::string> columns;
};

struct UlogLog {
  std::string name;  ///< the file, for messages
  int version = 0;
  std::uint64_t start_us = 0;  ///< the header's timestamp [us]
  std::array<std::uint8_t, 8> compat_flags{};
  std::array<std::uint8_t, 8> incompat_flags{};
  std::vector<std::uint64_t> appended_offsets;  ///< the non-zero ones, in the file's order
  std::map<std::string, UlogFormat> formats;
  std::map<std::string, std::string> info;  ///< I: key -> value (numbers as text)
  std::map<std::string, std::vector<std::string>> info_multiple;  ///< M, parts joined
  std::map<std::string, double> parameters;                       ///< P: the last value of each
  std::map<std::string, double> default_parameters;               ///< Q: the last default of each
  std::size_t parameter_changes = 0;            ///< P messages in the data section
  std::vector<UlogSubscription> subscriptions;  ///< every A message
  std::vector<UlogTopic> topics;                ///< the wanted subscriptions
  std::vector<UlogString> strings;              ///< the first 10,000 L and C messages
  std::size_t string_count = 0;                 ///< every L and C message
  std::vector<UlogDropout> dropouts;            ///< the first 10,000
  std::size_t dropout_count = 0;
  double dropout_total = 0.0;      ///< [s], every dropout
  std::size_t message_count = 0;   ///< every complete message read (header excluded)
  std::size_t data_count = 0;      ///< D messages
  std::size_t sync_count = 0;      ///< S messages
  std::vector<std::string> notes;  ///< what was skipped or cut off
  /// The wanted topic of that name and multi_id, or nullptr.
  const UlogTopic* topic(const std::string& topic_name, int multi_id = 0) const;
};

/// Parse a ULog log; `wanted`: the topics to decode (empty: every topic, every instance).
/// Throws UlogError (see above).
UlogLog parse_ulog(std::span<const std::uint8_t> bytes, const std::string& name,
                   const std::vector<UlogWanted>& wanted = {});

/// The bytes a ULog primitive type occupies ("float": 4), or 0 if it is not one.
int ulog_type_size(const std::string& type);

/// True when the bytes start with the ULog magic.
bool is_ulog(std::span<const std::uint8_t> bytes);

}  // namespace slung::io
