// softdeca: physics-based facial animation (SoftDECA). One program, many subcommands.
#include <mpi.h>

#include <cstdio>
#include <memory>

#include "cli/command.hpp"
#include "core/error.hpp"
#include "core/log.hpp"

namespace softdeca::cli {
namespace {
std::vector<std::string> g_extras;
struct Entry {
  CLI::App* sub;
  Run run;
};
std::vector<Entry>& entries() {
  static std::vector<Entry> e;
  return e;
}
}  // namespace

CLI::App* Registrar::add(const std::string& name, const std::string& help, Run run) {
  CLI::App* sub = app.add_subcommand(name, help);
  entries().push_back({sub, std::move(run)});
  return sub;
}

const std::vector<std::string>& extra_args() { return g_extras; }

}  // namespace softdeca::cli

int main(int argc, char** argv) {
  using namespace softdeca;
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  log::set_rank(rank);

  CLI::App app{"softdeca: physics-based facial animation (SoftDECA, Wagner et al. MIG 2023)", "softdeca"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "softdeca 0.1.0");
  cli::Registrar registrar{app};
  cli::register_all(registrar);

  int code = kExitOk;
  try {
    try {
      app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
      code = app.exit(e);
      if (code != 0) code = kExitBadInput;
      MPI_Finalize();
      return code;
    }
    for (auto& entry : cli::entries()) {
      if (!entry.sub->parsed()) continue;
      cli::g_extras = entry.sub->remaining();
      code = entry.run();
    }
  } catch (const InputError& e) {
    log::error("%s", e.what());
    code = kExitBadInput;
  } catch (const std::exception& e) {
    log::error("%s", e.what());
    code = kExitFailure;
  }
  MPI_Finalize();
  return code;
}
