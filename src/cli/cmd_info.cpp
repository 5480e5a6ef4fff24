// softdeca info: versions of softdeca and of the libraries it was built with.
#include <hdf5.h>
#include <mpi.h>

#include <filesystem>

#include "cli/command.hpp"
#include "core/summary.hpp"
#include "lhm/head_model.hpp"

namespace softdeca::cli {

void register_info(Registrar& r) {
  static std::string out;
  CLI::App* sub = r.add("info", "print the build configuration (versions of softdeca and its libraries)", [] {
    unsigned maj, min, rel;
    H5get_libversion(&maj, &min, &rel);
    char mpi_version[MPI_MAX_LIBRARY_VERSION_STRING];
    int len = 0;
    MPI_Get_library_version(mpi_version, &len);
    Json j;
    j["softdeca"] = "0.1.0";
    j["template_version"] = lhm::kTemplateVersion;
    j["hdf5"] = std::to_string(maj) + "." + std::to_string(min) + "." + std::to_string(rel);
    j["mpi"] = std::string(mpi_version, mpi_version + std::strlen(mpi_version));
    std::printf("%s\n", j.dump(2).c_str());
    if (!out.empty()) {
      StagedOutput staged(out);
      write_json_atomic(staged.path("summary.json"), j);
      staged.commit();
    }
    return 0;
  });
  sub->add_option("--out", out, "folder for summary.json");
}

}  // namespace softdeca::cli
