// TEST ONLY: the subcommand list of softdeca_sweep_tools, a build of the real softdeca main with
// only the sweep commands (sweep, merge, sweep-status). Used by the CLI tests while the full
// softdeca cannot link yet (LHM/FEM stages not landed); the same sources as the real program.
#include "cli/command.hpp"

namespace softdeca::cli {
void register_sweep(Registrar& r);
void register_merge(Registrar& r);
void register_all(Registrar& r) {
  register_sweep(r);
  register_merge(r);
}
}  // namespace softdeca::cli
