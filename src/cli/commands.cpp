// The list of softdeca subcommands, in the order `softdeca --help` shows them.
#include "cli/command.hpp"

namespace softdeca::cli {

void register_info(Registrar& r);
void register_template(Registrar& r);
void register_identity(Registrar& r);
void register_fit(Registrar& r);
void register_import(Registrar& r);
void register_blendshapes(Registrar& r);
void register_export_rig(Registrar& r);
void register_simulate(Registrar& r);
void register_sweep(Registrar& r);
void register_merge(Registrar& r);
void register_train(Registrar& r);
void register_eval(Registrar& r);
void register_bench(Registrar& r);
void register_study(Registrar& r);

void register_all(Registrar& r) {
  register_info(r);
  register_template(r);
  register_identity(r);
  register_fit(r);
  register_import(r);
  register_blendshapes(r);
  register_export_rig(r);
  register_simulate(r);
  register_sweep(r);
  register_merge(r);
  register_train(r);
  register_eval(r);
  register_bench(r);
  register_study(r);
}

}  // namespace softdeca::cli
