// cli/interrupt.cpp — the signal handlers. A handler can only reach globals: these two are the program's only
// ones, and they live here, in the CLI.
#include "interrupt.h"

#include <csignal>

namespace phongrt::cli {
namespace {

std::atomic<bool> g_interrupted{false};
std::atomic<int> g_signal{0};
struct sigaction g_old_int {}, g_old_term {};

extern "C" void on_signal(int signal) {
  g_signal.store(signal);
  g_interrupted.store(true);
}

}  // namespace

InterruptGuard::InterruptGuard() {
  g_interrupted = false;
  g_signal = 0;
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, &g_old_int);
  sigaction(SIGTERM, &action, &g_old_term);
}

InterruptGuard::~InterruptGuard() {
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
}

const std::atomic<bool>* InterruptGuard::flag() const { return &g_interrupted; }

void InterruptGuard::request_stop() { g_interrupted = true; }

int InterruptGuard::exit_code() const { return g_signal.load() == SIGTERM ? 143 : 130; }

}  // namespace phongrt::cli
