// Ctrl-C for commands that put their outputs in place only at the end
// (vsnsim, vsncal calibrate): before that an interrupt (SIGINT, SIGTERM)
// prints "<program>: interrupted, nothing written" and exits 130 at once;
// while an InterruptGuard lives it is held back, so that the outputs are put
// in place whole or not at all (Pending() says whether one came meanwhile).
#pragma once

namespace vsn {

// Installs the handler. `program` must outlive the process (a literal).
void ExitOnInterrupt(const char* program);

// Interrupts back to their default (e.g. before a long live phase).
void DefaultInterrupts();

class InterruptGuard {
 public:
  InterruptGuard();   // holds SIGINT and SIGTERM back
  ~InterruptGuard();  // releases them: one that came meanwhile is delivered now
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
  bool Pending() const;  // an interrupt came while held
};

}  // namespace vsn
