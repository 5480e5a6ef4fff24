// softdeca merge A.h5 B.h5 ... --out ALL.h5: join results files of one spec (job-array slices,
// partial runs) into one file equal to a single run's. Also: softdeca sweep-status FILE.
// Both work on rank 0 only (serial HDF5); under mpirun the other ranks wait for its outcome, and
// an error on rank 0 reaches every rank (rank0_check), so all exit with its code.
#include <mpi.h>

#include <cstdio>
#include <filesystem>

#include "cli/command.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/summary.hpp"
#include "mpi/driver.hpp"
#include "core/rank0.hpp"
#include "sweep/results.hpp"

namespace fs = std::filesystem;

namespace softdeca::cli {

void register_merge(Registrar& r) {
  static std::vector<std::string> inputs;
  static std::string out;
  CLI::App* sub = r.add("merge", "join sweep results files of one spec into one", [] {
    rank0_check(MPI_COMM_WORLD, [] {
      if (fs::is_directory(out)) throw InputError(out, "--out", "is a directory (expected FILE.h5)");
      if (fs::path(out).has_parent_path()) fs::create_directories(fs::path(out).parent_path());
      const sweep::ResultsInfo m = sweep::merge_results(inputs, out);
      h5::Handle f = h5::open_file(out, false);
      h5::Handle faces(H5Dopen2(f, "meta/skin_faces", H5P_DEFAULT));
      h5::Handle space(H5Dget_space(faces));
      hsize_t dims[2] = {0, 0};
      H5Sget_simple_extent_dims(space, dims, nullptr);
      fs::path xmf(out);
      xmf.replace_extension(".xmf");
      sweep::write_xdmf(xmf.string(), fs::path(out).filename().string(), m.num_samples, m.num_vertices,
                        static_cast<long long>(dims[0]));
      Json j;
      j["command"] = "merge";
      j["inputs"] = inputs;
      j["out"] = out;
      j["spec_hash"] = m.spec_hash;
      j["samples_total"] = m.num_samples;
      j["status"] = {{"done", m.count(sweep::kDone)}, {"failed", m.count(sweep::kFailed)},
                     {"pending", m.count(sweep::kPending)}};
      write_json_atomic(mpi::summary_path(out), j);
      log::info("merged %zu files into %s: %lld done, %lld failed, %lld pending", inputs.size(), out.c_str(),
                m.count(sweep::kDone), m.count(sweep::kFailed), m.count(sweep::kPending));
    });
    return kExitOk;
  });
  sub->add_option("inputs", inputs, "results files (same spec)")->required();
  sub->add_option("--out", out, "merged results file (must not exist)")->required();

  static std::string status_file, same_as;
  static bool done_only = false;
  CLI::App* st = r.add("sweep-status", "print the row counts of a sweep results file as JSON", [] {
    int code = kExitOk;
    rank0_check(MPI_COMM_WORLD, [&code] {
      const sweep::ResultsInfo info = sweep::inspect_results(status_file);
      Json j;
      j["file"] = status_file;
      j["spec_hash"] = info.spec_hash;
      // What computed the rows (a restart or merge needs them equal; softdeca info: this build's).
      j["physics_version"] = info.physics_version;
      j["physics_options"] = info.physics_options;
      j["template_version"] = info.template_version;
      j["samples_total"] = info.num_samples;
      j["done"] = info.count(sweep::kDone);
      j["failed"] = info.count(sweep::kFailed);
      j["pending"] = info.count(sweep::kPending);
      if (!same_as.empty()) {
        const std::string diff = sweep::compare_results(status_file, same_as, done_only);
        j["same_as"] = same_as;
        j["same"] = diff.empty();
        if (!diff.empty()) j["difference"] = diff;
        code = diff.empty() ? kExitOk : kExitFailure;
      }
      std::printf("%s\n", j.dump().c_str());
    });
    MPI_Bcast(&code, 1, MPI_INT, 0, MPI_COMM_WORLD);
    return code;
  });
  st->add_option("file", status_file, "results file")->required();
  st->add_option("--same-as", same_as, "exit 1 unless FILE's rows equal this file's bitwise (not stats)");
  st->add_flag("--done-only", done_only, "with --same-as: compare only the rows done in FILE");
}

}  // namespace softdeca::cli
