#pragma once
// What slung's MCAP writer (io/log_mcap.hpp) and reader (io/mcap_read.hpp) share of the
// format (https://mcap.dev/spec, major version 0): the magic, the record opcodes, the CRC-32.

#include <array>
#include <cstddef>
#include <cstdint>

namespace slung::io::mcap {

/// The 8 bytes at the start and at the end of every MCAP file.
inline constexpr char kMagic[] = "\x89MCAP0\r\n";
inline constexpr std::size_t kMagicSize = 8;

/// Record opcodes (spec: "Records").
enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), as zlib's crc32(): start at
/// 0xFFFFFFFF, crc_update() over the bytes, finish with ~.
inline const std::array<std::uint32_t, 256>& crc_table() {
  static const std::array<std::uint32_t, 256> t = [] {
    std::array<std::uint32_t, 256> table{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1U) ? 0xEDB88320U ^ (c >> 1) : c >> 1;
      table[i] = c;
    }
    return table;
  }();
  return t;
}
inline std::uint32_t crc_update(std::uint32_t c, const unsigned char* p, std::size_t n) {
  const auto& t = crc_table();
  for (std::size_t i = 0; i < n; ++i) c = t[(c ^ p[i]) & 0xFFU] ^ (c >> 8);
  return c;
}

}  // namespace slung::io::mcap
