// softdeca simulate SCENE --out DIR [PETSc options]: quasi-static hyperelastic solve of a scene.
// The scene's `kind` picks the runner (fem/scene.hpp); options CLI11 does not know go to PETSc.
#include <mpi.h>

#include "cli/command.hpp"
#include "fem/petsc_session.hpp"
#include "fem/scene.hpp"

namespace softdeca::cli {

void register_simulate(Registrar& r) {
  static std::string scene, out;
  CLI::App* sub = r.add("simulate", "solve a scene (plain tet mesh or head); extra -options go to PETSc", [] {
    fem::PetscSession petsc(extra_args());
    const toml::table table = fem::load_scene(scene);
    const std::string kind = fem::scene_kind(table, scene);
    return fem::find_scene_runner(kind, scene)(table, scene, out, MPI_COMM_WORLD);
  });
  sub->add_option("scene", scene, "scene file (TOML)")->required();
  sub->add_option("--out", out, "output folder (summary.json, deformed.vtu)")->required();
  sub->allow_extras();
}

}  // namespace softdeca::cli
