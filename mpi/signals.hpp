#pragma once
// SIGTERM / SIGUSR1 (Slurm's warning before preemption or the time limit): set a flag that the
// sweep loop polls between samples. Async-signal-safe: the handler only writes a sig_atomic_t.
#include <csignal>

namespace softdeca::mpi {

/// Install the handlers (idempotent). Previous handlers are restored by restore_stop_signals().
void install_stop_signals();
void restore_stop_signals();
/// The signal number received (SIGTERM or SIGUSR1), or 0.
int stop_signal();
/// For tests: pretend a signal arrived / forget it.
void request_stop(int signo);
void clear_stop();

}  // namespace softdeca::mpi
