#pragma once
// Progress of long work on a terminal (`slung sweep`, `compare`, long `run`s, `fly`): one
// line on stderr, redrawn four times a second by a thread of its own, with what is done,
// the rate and the time left. update() only stores numbers (atomics), so that a caller in a
// real-time loop never waits on the terminal. Off when stderr is not a terminal or with
// --quiet: then nothing is printed at all.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace slung::io {

/// "0:42", "1:05:07": a duration in seconds, rounded up to whole seconds.
std::string format_duration(double seconds);

/// True when stderr is a terminal.
bool stderr_is_terminal();

class Progress {
 public:
  /// label leads the line ("sweep"); unit names what is counted ("runs", "s"); total is how
  /// many there are. detail(a, b), if given, formats the two extra numbers of update() (on
  /// the printing thread).
  /// quiet_until_update: draw nothing before the first update() (a line that waits for its
  /// work to start, as fly's flight line waits for the vehicle).
  Progress(std::string label, std::string unit, double total, bool enabled,
           std::function<std::string(double, double)> detail = {}, bool quiet_until_update = false);
  ~Progress();  ///< finish()
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  /// done of total so far, and two numbers for the detail; never blocks, never allocates.
  void update(double done, double a = 0.0, double b = 0.0) noexcept;
  /// Stop redrawing and leave the last line on the terminal (idempotent; waits for the
  /// drawing thread).
  void finish();
  /// Ask the drawing thread to draw its last line and stop, without waiting for it (for a
  /// real-time loop); finish() or the destructor joins it later.
  void close() noexcept;
  bool enabled() const { return enabled_; }

  /// The line as drawn now (without the carriage return); for tests.
  std::string line() const;

 private:
  void loop();
  std::string label_, unit_;
  double total_;
  bool enabled_;
  std::function<std::string(double, double)> detail_;
  std::chrono::steady_clock::time_point start_;
  std::atomic<double> done_{0.0}, a_{0.0}, b_{0.0};
  std::atomic<bool> updated_{false}, closing_{false};
  bool quiet_until_update_ = false;
  std::mutex lock_;
  std::condition_variable wake_;
  bool stop_ = false, finished_ = false;
  std::thread thread_;
};

}  // namespace slung::io
