#pragma once
// Messages quote what a user gave (a value, a key, a file name): a control character in it
// would end the one-line message early, move the terminal's cursor or ring its bell. Every
// error of the io layer passes its text through printable(), so none reaches a terminal raw.

#include <cstdio>
#include <string>
#include <string_view>

namespace slung::io {

/// `text` with each control character (below 0x20, and 0x7F) written as \n, \t, \r or \xNN
/// and nothing else changed (UTF-8 passes through).
inline std::string printable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u != 0x7F) {
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\r') {
      out += "\\r";
    } else {
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02X", u);
      out += b;
    }
  }
  return out;
}

}  // namespace slung::io
