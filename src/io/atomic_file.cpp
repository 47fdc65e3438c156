#include "slung/io/atomic_file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace slung::io {

namespace fs = std::filesystem;

namespace {

std::string reason(int error) { return std::strerror(error); }

}  // namespace

AtomicFile::AtomicFile(fs::path target)
    : target_(std::move(target)),
      temporary_(target_.string() + ".tmp-" + std::to_string(::getpid())) {
  file_ = std::fopen(temporary_.c_str(), "wb");
  if (file_ == nullptr) fail("cannot create", errno);
}

AtomicFile::~AtomicFile() {
  if (file_ != nullptr) std::fclose(file_);
  if (!committed_) {
    std::error_code ec;
    fs::remove(temporary_, ec);
  }
}

void AtomicFile::fail(const char* what, int error) {
  if (file_ != nullptr) std::fclose(file_);
  file_ = nullptr;
  std::error_code ec;
  fs::remove(temporary_, ec);
  throw WriteError(target_.string() + ": " + what + " (" + reason(error) + ")");
}

void AtomicFile::write(const char* data, std::size_t n) {
  if (file_ == nullptr) throw WriteError(target_.string() + ": write after close");
  if (n > 0 && std::fwrite(data, 1, n, file_) != n) fail("cannot write", errno);
}

void AtomicFile::commit() {
  if (file_ == nullptr) throw WriteError(target_.string() + ": commit after close");
  if (std::fflush(file_) != 0) fail("cannot write", errno);
  if (::fsync(::fileno(file_)) != 0) fail("cannot sync", errno);
  std::FILE* f = file_;
  file_ = nullptr;
  if (std::fclose(f) != 0) fail("cannot close", errno);
  if (std::rename(temporary_.c_str(), target_.c_str()) != 0)
    fail("cannot rename into place", errno);
  committed_ = true;
}

void write_file(const fs::path& file, const std::string& text) {
  AtomicFile f(file);
  f.write(text);
  f.commit();
}

void append_durably(std::FILE* file, const fs::path& name, const std::string& text) {
  const int error = [&] {
    if (std::fwrite(text.data(), 1, text.size(), file) != text.size()) return errno;
    if (std::fflush(file) != 0) return errno;
    if (::fsync(::fileno(file)) != 0) return errno;
    return 0;
  }();
  if (error != 0) throw WriteError(name.string() + ": cannot write (" + reason(error) + ")");
}

void remove_owned(const fs::path& dir, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    std::error_code ec;
    fs::remove_all(dir / n, ec);
    if (ec)
      throw WriteError((dir / n).string() + ": cannot remove the old output (" + ec.message() +
                       ")");
  }
}

}  // namespace slung::io
