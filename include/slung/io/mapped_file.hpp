#pragma once
// A file's bytes mapped read-only into memory (POSIX mmap): a log of any size is read without
// copying it, and pages the parser never touches are never loaded. std::runtime_error naming
// the path and the reason if it cannot be opened or mapped, or is not a regular file.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace slung::io {

class MappedFile {
 public:
  explicit MappedFile(const std::string& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  std::span<const std::uint8_t> bytes() const { return {data_, size_}; }

 private:
  const std::uint8_t* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace slung::io
