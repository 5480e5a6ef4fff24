#pragma once
// The sweep results file (one HDF5 file per sweep; schema in docs/results-format.md).
// Creation and inspection are serial (rank 0); rows are written through RowWriter, which works on
// a file opened serially or with the MPI-IO driver (then every rank opens it collectively and
// each row is written by one rank with independent I/O: pre-allocated datasets mean no metadata
// changes after creation).
#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

#include "core/h5.hpp"
#include "core/mesh.hpp"
#include "fem/sample_api.hpp"
#include "sweep/evaluator.hpp"
#include "sweep/spec.hpp"

namespace softdeca::sweep {

inline constexpr const char* kResultsFormat = "softdeca-sweep-results";
/// 2: adds /identities (each identity's neutral skin, 52 deltas and identity-space code).
/// 3: adds sequences: /samples/sequence, /samples/frame, /samples/time and /meta/sequence_names
/// (a sequence's frame rows; expression -1 on them).
/// Readers accept 1 to 3; this softdeca writes 3.
inline constexpr long long kResultsFormatVersion = 3;
inline constexpr std::size_t kReasonLength = 128;  ///< bytes of /samples/reason entries

/// /samples/status values.
enum RowStatus : std::int8_t { kPending = 0, kDone = 1, kFailed = 2 };

/// Column names of /samples/stats (N by K float64).
const std::vector<std::string>& stats_columns();

/// What the driver knows about a finished sample besides the FEM's stats.
struct RowInfo {
  int tries = 1;              ///< solves tried (1 = first try converged)
  double initial_step = 0;    ///< SolveControls.initial_step of the last try
  int group = 0, rank = 0;    ///< rank group and world rank that wrote the row
  double wall_seconds = 0;    ///< all tries together
};
/// One /samples/stats row, stats_columns() order.
std::vector<double> stats_row(const fem::SolveStats& s, const RowInfo& info);

/// Create `path` (serial; atomic: written to a temporary name, then renamed). Writes /meta and
/// every input dataset of /samples; the output datasets are allocated, chunked by sample, and
/// every status is kPending.
void create_results(const std::string& path, const SweepSpec& spec, const std::vector<Sample>& samples,
                    const ResultsLayout& layout);

/// Header and status column of an existing results file.
struct ResultsInfo {
  std::string spec_hash;
  long long format_version = 0;
  long long num_samples = 0;
  int num_vertices = 0;
  long long template_version = 0;  ///< /meta/template_version (0: absent)
  long long physics_version = 0;   ///< /meta/physics_version (0: absent, a file older than the attribute)
  std::string physics_options;     ///< /meta/physics_options ("": none set, or a file older than it)
  std::vector<std::int8_t> status;
  /// /identities/status per identity (1 written, 0 not yet); empty for a version-1 file.
  std::vector<std::int8_t> identity_status;
  long long count(RowStatus s) const;
};
/// Open read-only and validate (is a softdeca results file, not truncated, readable status).
/// InputError(path, field, problem) on anything wrong; never modifies the file.
ResultsInfo inspect_results(const std::string& path);

/// Rows of `file` (described by `info`) may join rows computed by `physics_version` with the
/// result-changing options `physics_options` (fem::physics_options) on template
/// `template_version` only when all three match: otherwise InputError(file,
/// "/meta/physics_version", "/meta/physics_options" or "/meta/template_version", what differs;
/// `action` says what was refused, e.g. "refusing to restart (file left untouched)").
void check_same_physics(const std::string& file, const ResultsInfo& info, long long physics_version,
                        const std::string& physics_options, long long template_version, const std::string& other,
                        const std::string& action);

/// Writes result rows. Constructing and destroying it opens/closes datasets (collective under
/// MPI-IO); write() is independent (one rank per row).
class RowWriter {
 public:
  explicit RowWriter(hid_t file);
  /// Writes positions, linear, stats and reason of `row`, and only then its status.
  ///   skin, linear  V by 3 (may be empty for a failed row)
  void write(long long row, const RowMatX3d& skin, const RowMatX3d& linear,
             const std::vector<double>& stats, const std::string& reason, RowStatus status);
  /// Copy row `row` of `src` (another results file of the same spec) into this file.
  void copy_row_from(hid_t src, long long row);

 private:
  h5::Handle positions_, linear_, stats_, reason_, status_;
  int num_vertices_ = 0;
  std::size_t num_stats_ = 0;
};

/// Writes /identities rows (format 2): neutral, deltas and code of identity `i`, then its status.
/// Independent I/O like RowWriter (one rank per identity).
class IdentityWriter {
 public:
  explicit IdentityWriter(hid_t file);
  void write(int identity, const IdentityRig& rig);
  /// Copy identity `i` of `src` (a format-2 file of the same spec) into this file.
  void copy_from(hid_t src, int identity);

 private:
  /// neutral V*3, deltas 52*V*3, code C values; status last.
  void write_rows(int identity, const float* neutral, const float* deltas, const double* code, std::int8_t status);
  h5::Handle neutral_, deltas_, code_, status_;
  int num_vertices_ = 0, code_size_ = 0;
};

/// ParaView/VisIt sidecar: an XDMF temporal collection with one triangle grid per sample whose
/// geometry is the sample's row of /samples/positions (attribute "linear": the linear rig).
/// `h5_name` is the results file's name as seen from the .xmf (same folder).
void write_xdmf(const std::string& xmf_path, const std::string& h5_name, long long num_samples,
                int num_vertices, long long num_faces);

/// Compare the sample rows of two results files of one spec: params, weights, positions, linear,
/// reason and status bitwise (not stats: they hold timings). With `done_only`, only rows done in
/// `a` are compared (each must be done and equal in `b`). Returns "" when equal, else what differs.
std::string compare_results(const std::string& a, const std::string& b, bool done_only);

/// Join results files of one spec (e.g. array-job slices) into `output` (created; must not
/// exist): rows done or failed in any input are taken from it; rows done in several inputs must
/// agree. InputError on different specs or unreadable inputs. Returns the merged header.
ResultsInfo merge_results(const std::vector<std::string>& inputs, const std::string& output);

}  // namespace softdeca::sweep
