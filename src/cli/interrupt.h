// cli/interrupt.h — Ctrl-C and SIGTERM stop a long command cleanly: while an InterruptGuard lives, the signals
// set a flag that the render loop and the study poll between tiles and frames, instead of killing the process.
#pragma once

#include <atomic>

namespace phongrt::cli {

/// Installs SIGINT/SIGTERM handlers for its lifetime (one guard at a time) and clears the flag.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

  /// The flag to hand to RenderOptions::cancel or StudyOptions::cancel.
  const std::atomic<bool>* flag() const;
  /// Sets the flag without a signal: the command stops as if interrupted (e.g. when a checkpoint cannot be saved).
  void request_stop();
  /// The exit code for the signal that stopped the command: 143 for SIGTERM, 130 otherwise.
  int exit_code() const;
};

}  // namespace phongrt::cli
