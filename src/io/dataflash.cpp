#include "slung/io/dataflash.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

namespace slung::io {

namespace {

constexpr std::uint8_t kHead1 = 0xA3, kHead2 = 0x95;
constexpr int kFmtType = 128;
constexpr int kFmtLength = 89;  // header 3 + B B n N Z
constexpr std::size_t kMostNotes = 10;

template <typename T>
T read_le(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));  // the hosts slung builds on are little-endian, as the log is
  return v;
}

// text of a fixed char field, up to its first NUL, printable ASCII only ('?' otherwise)
std::string text(const std::uint8_t* p, std::size_t n) {
  std::string s;
  for (std::size_t i = 0; i < n && p[i] != 0; ++i)
    s.push_back(p[i] >= 0x20 && p[i] < 0x7f ? static_cast<char>(p[i]) : '?');
  return s;
}

[[noreturn]] void fail(const std::string& file, std::size_t offset, const std::string& what) {
  throw DataFlashError(file + ": offset " + std::to_string(offset) + ": " + what);
}

std::vector<std::string> split_columns(const std::string& s) {
  std::vector<std::string> out;
  std::string c;
  std::istringstream in(s);
  while (std::getline(in, c, ',')) out.push_back(c);
  if (!s.empty() && s.back() == ',') out.push_back("");
  return out;
}

bool is_text(char c) { return c == 'n' || c == 'N' || c == 'Z'; }

// one field's value as a number (text and arrays: NaN)
double number(char c, const std::uint8_t* p) {
  switch (c) {
    case 'b':
      return read_le<std::int8_t>(p);
    case 'B':
    case 'M':
      return read_le<std::uint8_t>(p);
    case 'h':
      return read_le<std::int16_t>(p);
    case 'H':
      return read_le<std::uint16_t>(p);
    case 'i':
      return read_le<std::int32_t>(p);
    case 'I':
      return read_le<std::uint32_t>(p);
    case 'f':
      return read_le<float>(p);
    case 'd':
      return read_le<double>(p);
    case 'c':
      return read_le<std::int16_t>(p) * 0.01;
    case 'C':
      return read_le<std::uint16_t>(p) * 0.01;
    case 'e':
      return read_le<std::int32_t>(p) * 0.01;
    case 'E':
      return read_le<std::uint32_t>(p) * 0.01;
    case 'L':
      return read_le<std::int32_t>(p) * 1e-7;
    case 'q':
      return static_cast<double>(read_le<std::int64_t>(p));
    case 'Q':
      return static_cast<double>(read_le<std::uint64_t>(p));
    default:
      return std::numeric_limits<double>::quiet_NaN();
  }
}

}  // namespace

int dataflash_field_size(char c) {
  switch (c) {
    case 'b':
    case 'B':
    case 'M':
      return 1;
    case 'h':
    case 'H':
    case 'c':
    case 'C':
      return 2;
    case 'i':
    case 'I':
    case 'f':
    case 'e':
    case 'E':
    case 'L':
    case 'n':
      return 4;
    case 'd':
    case 'q':
    case 'Q':
      return 8;
    case 'N':
      return 16;
    case 'Z':
    case 'a':
      return 64;
    default:
      return 0;
  }
}

int DataFlashMessages::column(const std::string& name) const {
  for (std::size_t i = 0; i < format.columns.size(); ++i)
    if (format.columns[i] == name) return static_cast<int>(i);
  return -1;
}

DataFlashLog parse_dataflash(std::span<const std::uint8_t> bytes, const std::string& name,
                             const std::vector<std::string>& wanted) {
  DataFlashLog log;
  log.name = name;
  const std::uint8_t* b = bytes.data();
  const std::size_t n = bytes.size();
  std::vector<const DataFlashFormat*> by_type(256, nullptr);
  auto want = [&](const std::string& type) {
    return wanted.empty() || std::find(wanted.begin(), wanted.end(), type) != wanted.end();
  };
  const std::size_t skip_limit = n / 100;  // more than 1 % of the file: not DataFlash
  std::size_t skip_runs = 0;
  std::size_t pos = 0;
  while (pos < n) {
    if (n - pos < 3 || b[pos] != kHead1 || b[pos + 1] != kHead2) {
      if (n - pos < 3 && b[pos] == kHead1 && (n - pos == 1 || b[pos + 1] == kHead2)) {
        log.notes.push_back("offset " + std::to_string(pos) +
                            ": the last message is cut off by the end of the file (ignored)");
        break;
      }
      // to the next header
      // (no further than the 1 % the file may skip: noise is not scanned to its end)
      std::size_t next = pos + 1;
      const std::size_t stop = pos + (skip_limit - std::min(skip_limit, log.skipped_bytes)) + 1;
      while (next + 1 < n && next <= stop && !(b[next] == kHead1 && b[next + 1] == kHead2)) ++next;
      if (next + 1 >= n) next = n;
      log.skipped_bytes += next - pos;
      if (skip_runs++ < kMostNotes)
        log.notes.push_back("offset " + std::to_string(pos) + ": " + std::to_string(next - pos) +
                            " bytes that are not a message skipped");
      if (log.skipped_bytes > skip_limit)
        fail(name, pos,
             "not a DataFlash log (more than " + std::to_string(skip_limit) + " of " +
                 std::to_string(n) + " bytes are not messages; a log starts with 0xA3 0x95)");
      pos = next;
      continue;
    }
    const int type = b[pos + 2];
    if (type == kFmtType) {
      if (n - pos < static_cast<std::size_t>(kFmtLength)) {
        log.notes.push_back("offset " + std::to_string(pos) +
                            ": the last message (FMT) is cut off by the end of the file (ignored)");
        break;
      }
      const std::uint8_t* p = b + pos + 3;
      DataFlashFormat f;
      f.type = p[0];
      f.length = p[1];
      f.name = text(p + 2, 4);
      f.format = text(p + 6, 16);
      f.columns = split_columns(text(p + 22, 64));
      int size = 3;
      for (char c : f.format) {
        const int s = dataflash_field_size(c);
        if (s == 0)
          fail(name, pos,
               "FMT of type " + std::to_string(f.type) + " (" + f.name +
                   ") has the unknown format character '" + std::string(1, c) + "'");
        size += s;
      }
      if (f.name.empty()) fail(name, pos, "FMT of type " + std::to_string(f.type) + " has no name");
      if (size != f.length)
        fail(name, pos,
             "FMT of type " + std::to_string(f.type) + " (" + f.name + ") says " +
                 std::to_string(f.length) + " bytes, its format " + f.format + " makes " +
                 std::to_string(size));
      if (f.columns.size() != f.format.size())
        fail(name, pos,
             "FMT of type " + std::to_string(f.type) + " (" + f.name + ") has " +
                 std::to_string(f.format.size()) + " fields and " +
                 std::to_string(f.columns.size()) + " column names");
      if (f.type == kFmtType && (f.length != kFmtLength || f.format != "BBnNZ"))
        fail(name, pos, "the FMT of FMT itself is not BBnNZ of 89 bytes");
      const DataFlashFormat* before = by_type[static_cast<std::size_t>(f.type)];
      if (before &&
          (before->length != f.length || before->format != f.format || before->name != f.name))
        fail(name, pos,
             "FMT redefines type " + std::to_string(f.type) + " (" + before->name + " " +
                 before->format + ") as " + f.name + " " + f.format);
      if (!before) {
        if (log.formats.count(f.name))
          fail(name, pos, "FMT gives the name " + f.name + " to a second type");
        const std::string key = f.name;
        log.formats[key] = f;
        by_type[static_cast<std::size_t>(f.type)] = &log.formats[key];
      }
      pos += kFmtLength;
      ++log.message_count;
      continue;
    }
    const DataFlashFormat* f = by_type[static_cast<std::size_t>(type)];
    if (!f && log.skipped_bytes > 0) {
      // after bytes that were not messages, a header of an unknown type is more of them
      log.skipped_bytes += 2;
      if (skip_runs++ < kMostNotes)
        log.notes.push_back("offset " + std::to_string(pos) + ": a header of type " +
                            std::to_string(type) + ", which has no FMT, skipped");
      if (log.skipped_bytes > skip_limit)
        fail(name, pos,
             "not a DataFlash log (" + std::to_string(log.skipped_bytes) + " of " +
                 std::to_string(n) + " bytes are not messages)");
      pos += 2;
      continue;
    }
    if (!f) fail(name, pos, "message type " + std::to_string(type) + " has no FMT before it");
    if (n - pos < static_cast<std::size_t>(f->length)) {
      log.notes.push_back("offset " + std::to_string(pos) + ": the last message (" + f->name +
                          ") is cut off by the end of the file (ignored)");
      break;
    }
    if (want(f->name)) {
      DataFlashMessages& m = log.messages[f->name];
      if (m.format.name.empty()) m.format = *f;
      std::vector<double> row;
      row.reserve(f->format.size());
      const std::uint8_t* p = b + pos + 3;
      for (std::size_t j = 0; j < f->format.size(); ++j) {
        const char c = f->format[j];
        row.push_back(number(c, p));
        if (is_text(c))
          m.text[f->columns[j]].push_back(
              text(p, static_cast<std::size_t>(dataflash_field_size(c))));
        p += dataflash_field_size(c);
      }
      m.rows.push_back(std::move(row));
    }
    pos += static_cast<std::size_t>(f->length);
    ++log.message_count;
  }
  if (skip_runs > kMostNotes)
    log.notes.push_back(std::to_string(skip_runs) +
                        " runs of bytes that are not messages in all (" +
                        std::to_string(log.skipped_bytes) + " bytes)");
  if (log.formats.empty()) fail(name, 0, "not a DataFlash log (no FMT message)");
  return log;
}

}  // namespace slung::io
