#pragma once
// The flight bridge's stop request: every signal that would end the process ends the loop
// instead, so that the report is written.

#include <csignal>

namespace slung::flight {

/// set by SIGINT, SIGTERM, SIGHUP or SIGQUIT once catch_signals() ran
inline volatile std::sig_atomic_t g_stop = 0;

inline void catch_signals() {
  for (int s : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) std::signal(s, [](int) { g_stop = 1; });
}

}  // namespace slung::flight
