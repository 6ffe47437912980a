#include "host/lib/util/interrupt.h"

#include <csignal>
#include <cstring>

#include <unistd.h>

namespace vsn {
namespace {

const char* g_program = "";

void OnInterrupt(int) {
  // Async-signal-safe only: write(2) and _exit(2).
  const char kMsg[] = ": interrupted, nothing written\n";
  ssize_t n = write(STDERR_FILENO, g_program, std::strlen(g_program));
  n = write(STDERR_FILENO, kMsg, sizeof kMsg - 1);
  (void)n;
  _exit(130);
}

sigset_t InterruptSet() {
  sigset_t s;
  sigemptyset(&s);
  sigaddset(&s, SIGINT);
  sigaddset(&s, SIGTERM);
  return s;
}

}  // namespace

void ExitOnInterrupt(const char* program) {
  g_program = program;
  struct sigaction sa = {};
  sa.sa_handler = OnInterrupt;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

void DefaultInterrupts() {
  signal(SIGINT, SIG_DFL);
  signal(SIGTERM, SIG_DFL);
}

InterruptGuard::InterruptGuard() {
  const sigset_t s = InterruptSet();
  sigprocmask(SIG_BLOCK, &s, nullptr);
}

InterruptGuard::~InterruptGuard() {
  const sigset_t s = InterruptSet();
  sigprocmask(SIG_UNBLOCK, &s, nullptr);
}

bool InterruptGuard::Pending() const {
  sigset_t p;
  sigemptyset(&p);
  sigpending(&p);
  return sigismember(&p, SIGINT) == 1 || sigismember(&p, SIGTERM) == 1;
}

}  // namespace vsn
