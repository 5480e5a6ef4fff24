// softdeca info: versions of softdeca and of the libraries it was built with; with --parameters
// the declared keys of scene files and sweep specs (unit, default, range, help).
#include <hdf5.h>
#include <mpi.h>

#include <filesystem>

#include "cli/command.hpp"
#include "core/summary.hpp"
#include "fem/parameters.hpp"
#include "fem/sample_api.hpp"
#include "lhm/head_model.hpp"
#include "sweep/spec.hpp"

namespace softdeca::cli {

void register_info(Registrar& r) {
  static std::string out;
  static bool parameters = false;
  CLI::App* sub = r.add("info", "print the build configuration (versions of softdeca and its libraries)", [] {
    unsigned maj, min, rel;
    H5get_libversion(&maj, &min, &rel);
    char mpi_version[MPI_MAX_LIBRARY_VERSION_STRING];
    int len = 0;
    MPI_Get_library_version(mpi_version, &len);
    Json j;
    j["softdeca"] = "0.1.0";
    j["template_version"] = lhm::kTemplateVersion;
    j["physics_version"] = fem::kPhysicsVersion;  // what this build's sweeps record (docs/results-format.md)
    j["hdf5"] = std::to_string(maj) + "." + std::to_string(min) + "." + std::to_string(rel);
    j["mpi"] = std::string(mpi_version, mpi_version + std::strlen(mpi_version));
    if (parameters) {
      // MATERIAL = [material] / [materials.REGION] (mesh scenes), [materials.fat] / [materials.muscle].
      std::printf("Scene files (softdeca simulate; MATERIAL = [material], [materials.REGION], [materials.fat], "
                  "[materials.muscle]):\n%s\nSweep specs (softdeca sweep; numbers under [materials] may be "
                  "[min, max] ranges, both ends checked):\n%s",
                  fem::parameter_table_text(fem::scene_parameters()).c_str(),
                  fem::parameter_table_text(sweep::spec_parameters()).c_str());
      Json scene = Json::array(), spec = Json::array();
      for (const auto& p : fem::scene_parameters()) scene.push_back(p.to_json());
      for (const auto& p : sweep::spec_parameters()) spec.push_back(p.to_json());
      j["parameters"] = {{"scene", scene}, {"sweep_spec", spec}};
    } else {
      std::printf("%s\n", j.dump(2).c_str());
    }
    if (!out.empty()) {
      StagedOutput staged(out);
      write_json_atomic(staged.path("summary.json"), j);
      staged.commit();
    }
    return 0;
  });
  sub->add_option("--out", out, "folder for summary.json");
  sub->add_flag("--parameters", parameters, "print every scene and sweep-spec key: unit, default, range, help");
}

}  // namespace softdeca::cli
