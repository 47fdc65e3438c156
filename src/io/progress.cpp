#include "slung/io/progress.hpp"

#include <unistd.h>

#include <cmath>

namespace slung::io {

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0.0) return "?";
  if (seconds > 1e8) return ">3 years";
  const long long s = static_cast<long long>(std::ceil(seconds));
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", s / 3600, (s / 60) % 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%lld:%02lld", s / 60, s % 60);
  return buf;
}

bool stderr_is_terminal() { return ::isatty(STDERR_FILENO) == 1; }

Progress::Progress(std::string label, std::string unit, double total, bool enabled,
                   std::function<std::string(double, double)> detail, bool quiet_until_update)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(total),
      enabled_(enabled),
      detail_(std::move(detail)),
      start_(std::chrono::steady_clock::now()),
      quiet_until_update_(quiet_until_update) {
  if (enabled_) thread_ = std::thread([this] { loop(); });
}

Progress::~Progress() { finish(); }

void Progress::update(double done, double a, double b) noexcept {
  a_.store(a, std::memory_order_relaxed);
  b_.store(b, std::memory_order_relaxed);
  done_.store(done, std::memory_order_release);
  updated_.store(true, std::memory_order_release);
}

void Progress::close() noexcept {
  closing_.store(true, std::memory_order_release);
  wake_.notify_all();
}

std::string Progress::line() const {
  const double done = done_.load(std::memory_order_acquire);
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  char buf[160];
  const bool whole = unit_ != "s";
  if (whole)
    std::snprintf(buf, sizeof buf, "%s: %.0f/%.0f %s", label_.c_str(), done, total_, unit_.c_str());
  else
    std::snprintf(buf, sizeof buf, "%s: %.1f/%.1f %s", label_.c_str(), done, total_, unit_.c_str());
  std::string out = buf;
  if (total_ > 0.0) {
    std::snprintf(buf, sizeof buf, " (%.0f %%)", 100.0 * std::min(done / total_, 1.0));
    out += buf;
  }
  if (done > 0.0 && elapsed > 0.0) {
    const double rate = done / elapsed;
    if (whole)
      std::snprintf(buf, sizeof buf, ", %.3g %s/s", rate, unit_.c_str());
    else
      std::snprintf(buf, sizeof buf, ", %.3gx real time", rate);
    out += buf;
    out += ", " + format_duration((total_ - done) / rate) + " left";
  }
  if (detail_)
    out += ", " + detail_(a_.load(std::memory_order_relaxed), b_.load(std::memory_order_relaxed));
  return out;
}

void Progress::loop() {
  std::unique_lock<std::mutex> g(lock_);
  bool drawn = false;
  for (;;) {
    const bool last = stop_ || closing_.load(std::memory_order_acquire);
    if (!quiet_until_update_ || updated_.load(std::memory_order_acquire)) {
      const std::string text = line();
      std::fprintf(stderr, "\r%s\033[K", text.c_str());
      std::fflush(stderr);
      drawn = true;
    }
    if (last) break;
    wake_.wait_for(g, std::chrono::milliseconds(250),
                   [this] { return stop_ || closing_.load(std::memory_order_acquire); });
  }
  if (drawn) {
    std::fputc('\n', stderr);
    std::fflush(stderr);
  }
}

void Progress::finish() {
  {
    std::lock_guard<std::mutex> g(lock_);
    if (finished_) return;
    finished_ = true;
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

}  // namespace slung::io
