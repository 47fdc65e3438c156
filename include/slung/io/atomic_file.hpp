#pragma once
// Every output slung writes is complete or absent: it is written under a temporary name in
// its own folder, each write checked, flushed and synced, then renamed into place. A file
// that fails is removed, and the error names the file and the system's reason.

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "slung/io/printable.hpp"

namespace slung::io {

/// An output file could not be written (disk full, permissions, ...): what() names the file
/// and the reason. The CLI exits 1.
class WriteError : public std::runtime_error {
 public:
  /// what() is `what` with its control characters escaped (io/printable.hpp)
  explicit WriteError(const std::string& what) : std::runtime_error(printable(what)) {}
};

class AtomicFile {
 public:
  /// Opens `target`'s temporary (target + ".tmp-<pid>") for writing; throws WriteError.
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();  ///< removes the temporary unless committed
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(const char* data, std::size_t n);  ///< throws WriteError
  void write(const std::string& text) { write(text.data(), text.size()); }
  /// Flush, sync, close and rename into place; throws WriteError (the target is untouched).
  void commit();

  const std::filesystem::path& temporary() const { return temporary_; }
  const std::filesystem::path& target() const { return target_; }

 private:
  [[noreturn]] void fail(const char* what, int error);
  std::filesystem::path target_, temporary_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
};

/// Write `text` to `file`, complete or not at all.
void write_file(const std::filesystem::path& file, const std::string& text);

/// Append one record to `file` and make it durable (written, flushed, synced) before
/// returning: the part files of a campaign. Throws WriteError.
void append_durably(std::FILE* file, const std::filesystem::path& name, const std::string& text);

/// Remove these files of `dir` if they are there (what a command owns before it rewrites
/// them, so that no stale output sits next to a new one); throws WriteError.
void remove_owned(const std::filesystem::path& dir, std::initializer_list<const char*> names);

}  // namespace slung::io
