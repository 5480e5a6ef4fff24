#include "mpi/signals.hpp"

namespace softdeca::mpi {
namespace {
volatile std::sig_atomic_t g_stop = 0;
struct sigaction g_old_term, g_old_usr1;
bool g_installed = false;

extern "C" void on_stop_signal(int signo) { g_stop = signo; }
}  // namespace

void install_stop_signals() {
  if (g_installed) return;
  struct sigaction sa = {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // keep MPI/PETSc system calls going; we poll the flag
  sigaction(SIGTERM, &sa, &g_old_term);
  sigaction(SIGUSR1, &sa, &g_old_usr1);
  g_installed = true;
}

void restore_stop_signals() {
  if (!g_installed) return;
  sigaction(SIGTERM, &g_old_term, nullptr);
  sigaction(SIGUSR1, &g_old_usr1, nullptr);
  g_installed = false;
}

int stop_signal() { return g_stop; }
void request_stop(int signo) { g_stop = signo; }
void clear_stop() { g_stop = 0; }

}  // namespace softdeca::mpi
