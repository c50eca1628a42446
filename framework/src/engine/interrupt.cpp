#include <csignal>

#include "bearnav/engine.hpp"

namespace bearnav {
namespace {

std::atomic<bool> interrupted{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" void set_interrupted(int) { interrupted.store(true); }

}  // namespace

const std::atomic<bool>* stop_on_interrupt() {
  static const bool installed = [] {
    struct sigaction action {};
    action.sa_handler = set_interrupted;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
    return true;
  }();
  (void)installed;
  return &interrupted;
}

}  // namespace bearnav
