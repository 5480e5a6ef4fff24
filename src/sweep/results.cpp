// Results file schema: creation (serial), validation, row writes (serial or MPI-IO), XDMF, merge.
#include "sweep/results.hpp"

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"

namespace fs = std::filesystem;

namespace softdeca::sweep {
namespace {

/// Chunk rows of the small per-sample datasets (stats, status, reason): whole chunks of rows so
/// that the chunk index stays small; positions/linear are chunked one sample per chunk.
constexpr hsize_t kSmallChunkRows = 1024;

h5::Handle create_dataset(hid_t loc, const std::string& name, hid_t type, std::vector<hsize_t> dims,
                          std::vector<hsize_t> chunk, bool fill_zero) {
  h5::Handle space(h5::check_id(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), name));
  h5::Handle dcpl(H5Pcreate(H5P_DATASET_CREATE));
  bool empty = false;
  for (hsize_t d : dims) empty |= d == 0;
  if (!empty) {
    for (std::size_t k = 0; k < chunk.size(); ++k) chunk[k] = std::max<hsize_t>(1, std::min(chunk[k], dims[k]));
    h5::check(H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()), name);
    // Allocate every chunk now: later row writes (possibly from many ranks through MPI-IO) then
    // never change the file's metadata.
    h5::check(H5Pset_alloc_time(dcpl, H5D_ALLOC_TIME_EARLY), name);
    h5::check(H5Pset_fill_time(dcpl, fill_zero ? H5D_FILL_TIME_ALLOC : H5D_FILL_TIME_NEVER), name);
  }
  return h5::Handle(h5::check_id(H5Dcreate2(loc, name.c_str(), type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT),
                                 "create " + name));
}

h5::Handle reason_type() {
  h5::Handle t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t, kReasonLength);
  H5Tset_strpad(t, H5T_STR_NULLTERM);
  return t;
}

/// Select row `row` of a dataset whose first dimension is the sample; returns (file space,
/// memory space) for a hyperslab of one row.
std::pair<h5::Handle, h5::Handle> row_spaces(hid_t ds, long long row) {
  h5::Handle fspace(H5Dget_space(ds));
  const int nd = H5Sget_simple_extent_ndims(fspace);
  std::vector<hsize_t> dims(nd), start(nd, 0), count(nd);
  H5Sget_simple_extent_dims(fspace, dims.data(), nullptr);
  if (row < 0 || static_cast<hsize_t>(row) >= dims[0]) throw std::out_of_range("results row out of range");
  start[0] = static_cast<hsize_t>(row);
  count[0] = 1;
  for (int k = 1; k < nd; ++k) count[k] = dims[k];
  h5::check(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr), "row select");
  h5::Handle mspace(H5Screate_simple(nd, count.data(), nullptr));
  return {std::move(fspace), std::move(mspace)};
}

void write_row(hid_t ds, long long row, hid_t mem_type, const void* data, const std::string& what) {
  auto [fspace, mspace] = row_spaces(ds, row);
  h5::check(H5Dwrite(ds, mem_type, mspace, fspace, H5P_DEFAULT, data), "write " + what);
}

void read_row(hid_t ds, long long row, hid_t mem_type, void* data, const std::string& what) {
  auto [fspace, mspace] = row_spaces(ds, row);
  h5::check(H5Dread(ds, mem_type, mspace, fspace, H5P_DEFAULT, data), "read " + what);
}

void write_u64(hid_t loc, const std::string& name, const std::vector<std::uint64_t>& v) {
  hsize_t n = v.size();
  h5::Handle space(H5Screate_simple(1, &n, nullptr));
  h5::Handle ds(h5::check_id(H5Dcreate2(loc, name.c_str(), H5T_STD_U64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), name));
  if (n) h5::check(H5Dwrite(ds, H5T_NATIVE_UINT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), name);
}

void write_i32(hid_t loc, const std::string& name, const std::vector<int>& v) {
  h5::write_matrix(loc, name, v.data(), v.size(), 0);
}

h5::Handle open_dataset(hid_t file, const std::string& name, const std::string& path) {
  if (!h5::exists(file, name)) throw InputError(path, name, "dataset missing (not a softdeca results file?)");
  h5::Handle ds(H5Dopen2(file, name.c_str(), H5P_DEFAULT));
  if (!ds.valid()) throw InputError(path, name, "cannot open dataset (file corrupted?)");
  return ds;
}

}  // namespace

const std::vector<std::string>& stats_columns() {
  static const std::vector<std::string> c = {
      "converged",       "newton_iterations", "load_steps",        "cutbacks",
      "residual_norm",   "min_det_F",         "solve_seconds",     "assembly_seconds",
      "linear_solve_seconds", "tries",        "initial_step",      "group",
      "rank",            "wall_seconds",      "inverted_tets",     "valid"};
  return c;
}

std::vector<double> stats_row(const fem::SolveStats& s, const RowInfo& info) {
  return {s.converged ? 1.0 : 0.0, double(s.newton_iterations), double(s.load_steps), double(s.cutbacks),
          s.residual_norm, s.min_det_F, s.seconds, s.assembly_seconds, s.linear_solve_seconds,
          double(info.tries), info.initial_step, double(info.group), double(info.rank), info.wall_seconds,
          double(s.inverted_tets), s.valid ? 1.0 : 0.0};
}

long long ResultsInfo::count(RowStatus s) const {
  long long n = 0;
  for (auto v : status) n += v == s;
  return n;
}

void create_results(const std::string& path, const SweepSpec& spec, const std::vector<Sample>& samples,
                    const ResultsLayout& layout) {
  const std::string tmp = path + ".creating." + std::to_string(::getpid());
  {
    h5::Handle f = h5::create_file(tmp);
    h5::Handle meta = h5::ensure_group(f, "meta");
    h5::write_attr(meta, "format", std::string(kResultsFormat));
    h5::write_attr(meta, "format_version", kResultsFormatVersion);
    h5::write_attr(meta, "spec_hash", spec.hash);
    h5::write_attr(meta, "spec_name", spec.name);
    h5::write_attr(meta, "template_version", static_cast<long long>(layout.template_version));
    h5::write_attr(meta, "physics_version", static_cast<long long>(layout.physics_version));
    h5::write_attr(meta, "physics_options", layout.physics_options);
    h5::write_attr(meta, "petsc_options", layout.petsc_options);
    h5::write_attr(meta, "evaluator", layout.evaluator);
    h5::write_attr(meta, "num_samples", static_cast<long long>(samples.size()));
    h5::write_attr(meta, "num_vertices", static_cast<long long>(layout.num_vertices));
    h5::write_attr(meta, "resolution_level", static_cast<long long>(spec.level));
    h5::write_attr(meta, "resolution_layers", static_cast<long long>(spec.layers));
    // The resolved values that changed defaults or are model options (docs/sweeps.md).
    h5::write_attr(meta, "newton_rtol", spec.solver.rtol);
    h5::write_attr(meta, "mouth_cut", static_cast<long long>(spec.mouth_cut));
    h5::write_strings(meta, "spec_text", {spec.text});
    h5::write_strings(meta, "spec_canonical", {spec.canonical.dump()});
    std::vector<std::string> pnames, punits;
    for (const auto& r : spec.materials.params) {
      pnames.push_back(r.name);
      punits.push_back(r.unit);
    }
    h5::write_strings(meta, "param_names", pnames);
    h5::write_strings(meta, "param_units", punits);
    h5::write_strings(meta, "blendshape_names", layout.blendshape_names);
    h5::write_strings(meta, "stats_columns", stats_columns());
    h5::write_strings(meta, "effects", spec.effects);
    std::vector<std::string> ids, exprs;
    for (const auto& i : spec.identities) ids.push_back(i.name);
    for (const auto& e : spec.expressions) exprs.push_back(e.name);
    h5::write_strings(meta, "identity_names", ids);
    h5::write_strings(meta, "expression_names", exprs);
    std::vector<std::string> sequences;
    for (const auto& q : spec.sequences) sequences.push_back(q.name);
    h5::write_strings(meta, "sequence_names", sequences);
    h5::write_matrix(meta, "skin_faces", layout.faces.data(), layout.faces.rows(), 3);
    // The spec's fixed per-vertex material maps ([local_materials] map_file): every row uses them
    // (its id carries their content hash), so they are stored once, one value per skin vertex,
    // for whoever learns from the rows: /meta/local_material_maps/{youngs_factor,strength_factor}.
    if (const auto& maps = spec.effect_settings.local_materials.maps) {
      h5::Handle mg = h5::ensure_group(meta, "local_material_maps");
      h5::write_attr(mg, "file", fs::path(spec.effect_settings.local_materials.map_file).filename().string());
      if (!maps->youngs.empty()) h5::write_matrix(mg, "youngs_factor", maps->youngs.data(), maps->youngs.size(), 0);
      if (!maps->strength.empty())
        h5::write_matrix(mg, "strength_factor", maps->strength.data(), maps->strength.size(), 0);
    }

    h5::Handle g = h5::ensure_group(f, "samples");
    const hsize_t N = samples.size(), V = layout.num_vertices, P = spec.materials.params.size();
    std::vector<double> params(N * P), weights(N * 52);
    std::vector<int> identity(N), expression(N), material(N), sequence(N), frame(N);
    std::vector<double> time(N);
    std::vector<std::uint64_t> id(N), seed(N);
    for (hsize_t i = 0; i < N; ++i) {
      const Sample& s = samples[i];
      std::copy(s.params.begin(), s.params.end(), params.begin() + i * P);
      std::copy(s.weights.begin(), s.weights.end(), weights.begin() + i * 52);
      identity[i] = s.identity;
      expression[i] = s.expression;
      material[i] = s.material;
      sequence[i] = s.sequence;
      frame[i] = s.frame;
      time[i] = s.time;
      id[i] = s.id;
      seed[i] = s.seed;
    }
    h5::write_matrix(g, "params", params.data(), N, P);
    h5::write_matrix(g, "weights", weights.data(), N, 52);
    write_i32(g, "identity", identity);
    write_i32(g, "expression", expression);
    write_i32(g, "material", material);
    write_i32(g, "sequence", sequence);
    write_i32(g, "frame", frame);
    h5::write_matrix(g, "time", time.data(), N, 0);
    write_u64(g, "id", id);
    write_u64(g, "seed", seed);
    create_dataset(g, "positions", H5T_IEEE_F32LE, {N, V, 3}, {1, V, 3}, false);
    create_dataset(g, "linear", H5T_IEEE_F32LE, {N, V, 3}, {1, V, 3}, false);
    create_dataset(g, "stats", H5T_IEEE_F64LE, {N, stats_columns().size()}, {kSmallChunkRows, stats_columns().size()}, true);
    create_dataset(g, "reason", reason_type(), {N}, {kSmallChunkRows}, true);
    create_dataset(g, "status", H5T_STD_I8LE, {N}, {kSmallChunkRows}, true);

    // /identities: one row per identity of the spec, written once when it is prepared.
    h5::Handle ig = h5::ensure_group(f, "identities");
    const hsize_t I = spec.identities.size(), C = layout.identity_code_names.size();
    h5::write_strings(ig, "code_names", layout.identity_code_names);
    create_dataset(ig, "neutral", H5T_IEEE_F32LE, {I, V, 3}, {1, V, 3}, false);
    create_dataset(ig, "deltas", H5T_IEEE_F32LE, {I, 52, V, 3}, {1, 52, V, 3}, false);
    create_dataset(ig, "code", H5T_IEEE_F64LE, {I, C}, {1, C}, false);
    create_dataset(ig, "status", H5T_STD_I8LE, {I}, {I}, true);
    h5::check(H5Fflush(f, H5F_SCOPE_GLOBAL), "flush " + tmp);
  }
  fs::rename(tmp, path);
}

ResultsInfo inspect_results(const std::string& path) {
  if (!fs::exists(path)) throw InputError(path, "", "does not exist");
  if (fs::is_directory(path)) throw InputError(path, "", "is a directory (expected a results .h5 file)");
  if (H5Fis_hdf5(path.c_str()) <= 0)
    throw InputError(path, "", "not an HDF5 file (corrupted?); left untouched");
  h5::Handle f;
  try {
    f = h5::open_file(path, false);
  } catch (const InputError&) {
    throw InputError(path, "", "cannot open as HDF5 (truncated or corrupted?); left untouched");
  }
  if (!h5::exists(f, "meta")) throw InputError(path, "/meta", "missing (not a softdeca results file)");
  h5::Handle meta(H5Gopen2(f, "meta", H5P_DEFAULT));
  ResultsInfo info;
  try {
    if (h5::read_attr_string(meta, "format", path) != kResultsFormat)
      throw InputError(path, "/meta/format", std::string("expected '") + kResultsFormat + "'");
    const long long version = h5::read_attr_int(meta, "format_version", path);
    if (version < 1 || version > kResultsFormatVersion)
      throw InputError(path, "/meta/format_version", "is " + std::to_string(version) + " (this softdeca reads 1.." +
                                                         std::to_string(kResultsFormatVersion) + ")");
    info.format_version = version;
    info.spec_hash = h5::read_attr_string(meta, "spec_hash", path);
    info.num_samples = h5::read_attr_int(meta, "num_samples", path);
    info.num_vertices = static_cast<int>(h5::read_attr_int(meta, "num_vertices", path));
    info.template_version = h5::read_attr_int_or(meta, "template_version", 0, path);
    info.physics_version = h5::read_attr_int_or(meta, "physics_version", 0, path);
    info.physics_options = h5::read_attr_string_or(meta, "physics_options", "", path);
  } catch (const std::runtime_error& e) {
    if (dynamic_cast<const InputError*>(&e)) throw;
    throw InputError(path, "/meta", std::string("unreadable (corrupted?): ") + e.what());
  }
  h5::Handle status = open_dataset(f, "samples/status", path);
  h5::Handle space(H5Dget_space(status));
  hsize_t n = 0;
  if (H5Sget_simple_extent_ndims(space) != 1) throw InputError(path, "/samples/status", "expected 1-D");
  H5Sget_simple_extent_dims(space, &n, nullptr);
  if (static_cast<long long>(n) != info.num_samples)
    throw InputError(path, "/samples/status", "length differs from /meta num_samples (corrupted?)");
  info.status.resize(n);
  if (n && H5Dread(status, H5T_NATIVE_INT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, info.status.data()) < 0)
    throw InputError(path, "/samples/status", "read failed (truncated or corrupted?); left untouched");
  // The big datasets must be readable to their last row (a truncated file fails here at the latest).
  for (const char* name : {"samples/positions", "samples/linear"}) {
    h5::Handle ds = open_dataset(f, name, path);
    if (info.num_samples > 0 && info.num_vertices > 0) {
      std::vector<float> row(static_cast<std::size_t>(info.num_vertices) * 3);
      try {
        read_row(ds, info.num_samples - 1, H5T_NATIVE_FLOAT, row.data(), name);
      } catch (const std::exception&) {
        throw InputError(path, std::string("/") + name, "last row unreadable (truncated?); left untouched");
      }
    }
  }
  for (auto s : info.status)
    if (s != kPending && s != kDone && s != kFailed)
      throw InputError(path, "/samples/status", "holds values other than 0, 1, 2 (corrupted?)");
  if (info.format_version >= 2) {
    h5::Handle ids = open_dataset(f, "identities/status", path);
    h5::Handle isp(H5Dget_space(ids));
    hsize_t ni = 0;
    if (H5Sget_simple_extent_ndims(isp) != 1) throw InputError(path, "/identities/status", "expected 1-D");
    H5Sget_simple_extent_dims(isp, &ni, nullptr);
    info.identity_status.resize(ni);
    if (ni && H5Dread(ids, H5T_NATIVE_INT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, info.identity_status.data()) < 0)
      throw InputError(path, "/identities/status", "read failed (truncated or corrupted?); left untouched");
    for (auto s : info.identity_status)
      if (s != 0 && s != 1) throw InputError(path, "/identities/status", "holds values other than 0, 1 (corrupted?)");
  }
  return info;
}

IdentityWriter::IdentityWriter(hid_t file) {
  neutral_ = h5::Handle(h5::check_id(H5Dopen2(file, "identities/neutral", H5P_DEFAULT), "open /identities/neutral"));
  deltas_ = h5::Handle(h5::check_id(H5Dopen2(file, "identities/deltas", H5P_DEFAULT), "open /identities/deltas"));
  code_ = h5::Handle(h5::check_id(H5Dopen2(file, "identities/code", H5P_DEFAULT), "open /identities/code"));
  status_ = h5::Handle(h5::check_id(H5Dopen2(file, "identities/status", H5P_DEFAULT), "open /identities/status"));
  h5::Handle space(H5Dget_space(neutral_));
  hsize_t dims[3] = {0, 0, 0};
  H5Sget_simple_extent_dims(space, dims, nullptr);
  num_vertices_ = static_cast<int>(dims[1]);
  h5::Handle cspace(H5Dget_space(code_));
  hsize_t cdims[2] = {0, 0};
  H5Sget_simple_extent_dims(cspace, cdims, nullptr);
  code_size_ = static_cast<int>(cdims[1]);
}

void IdentityWriter::write(int identity, const IdentityRig& rig) {
  const std::size_t n = static_cast<std::size_t>(num_vertices_) * 3;
  if (rig.neutral.rows() != num_vertices_ || rig.deltas.size() != 52)
    throw std::logic_error("identity rig has " + std::to_string(rig.neutral.rows()) + " vertices and " +
                           std::to_string(rig.deltas.size()) + " shapes; the file expects " +
                           std::to_string(num_vertices_) + " and 52");
  std::vector<float> neutral(n), deltas(52 * n);
  for (std::size_t k = 0; k < n; ++k) neutral[k] = static_cast<float>(rig.neutral.data()[k]);
  for (std::size_t i = 0; i < 52; ++i) {
    if (rig.deltas[i].rows() != num_vertices_) throw std::logic_error("identity rig delta of the wrong size");
    for (std::size_t k = 0; k < n; ++k) deltas[i * n + k] = static_cast<float>(rig.deltas[i].data()[k]);
  }
  // No code (an identity from a file): NaN, as documented.
  std::vector<double> code(static_cast<std::size_t>(code_size_), std::nan(""));
  if (rig.code.size() == code_size_) std::copy(rig.code.data(), rig.code.data() + code_size_, code.begin());
  write_rows(identity, neutral.data(), deltas.data(), code.data(), 1);
}

void IdentityWriter::write_rows(int identity, const float* neutral, const float* deltas, const double* code,
                                std::int8_t status) {
  write_row(neutral_, identity, H5T_NATIVE_FLOAT, neutral, "/identities/neutral");
  write_row(deltas_, identity, H5T_NATIVE_FLOAT, deltas, "/identities/deltas");
  if (code_size_ > 0) write_row(code_, identity, H5T_NATIVE_DOUBLE, code, "/identities/code");
  write_row(status_, identity, H5T_NATIVE_INT8, &status, "/identities/status");  // last
}

void IdentityWriter::copy_from(hid_t src, int identity) {
  const std::size_t n = static_cast<std::size_t>(num_vertices_) * 3;
  std::vector<float> neutral(n), deltas(52 * n);
  std::vector<double> code(static_cast<std::size_t>(code_size_));
  std::int8_t written = 0;
  h5::Handle ne(H5Dopen2(src, "identities/neutral", H5P_DEFAULT)), de(H5Dopen2(src, "identities/deltas", H5P_DEFAULT)),
      co(H5Dopen2(src, "identities/code", H5P_DEFAULT)), st(H5Dopen2(src, "identities/status", H5P_DEFAULT));
  read_row(ne, identity, H5T_NATIVE_FLOAT, neutral.data(), "/identities/neutral");
  read_row(de, identity, H5T_NATIVE_FLOAT, deltas.data(), "/identities/deltas");
  if (code_size_ > 0) read_row(co, identity, H5T_NATIVE_DOUBLE, code.data(), "/identities/code");
  read_row(st, identity, H5T_NATIVE_INT8, &written, "/identities/status");
  write_rows(identity, neutral.data(), deltas.data(), code.data(), written);
}

RowWriter::RowWriter(hid_t file) {
  positions_ = h5::Handle(h5::check_id(H5Dopen2(file, "samples/positions", H5P_DEFAULT), "open positions"));
  linear_ = h5::Handle(h5::check_id(H5Dopen2(file, "samples/linear", H5P_DEFAULT), "open linear"));
  stats_ = h5::Handle(h5::check_id(H5Dopen2(file, "samples/stats", H5P_DEFAULT), "open stats"));
  reason_ = h5::Handle(h5::check_id(H5Dopen2(file, "samples/reason", H5P_DEFAULT), "open reason"));
  status_ = h5::Handle(h5::check_id(H5Dopen2(file, "samples/status", H5P_DEFAULT), "open status"));
  h5::Handle space(H5Dget_space(positions_));
  hsize_t dims[3] = {0, 0, 0};
  H5Sget_simple_extent_dims(space, dims, nullptr);
  num_vertices_ = static_cast<int>(dims[1]);
  h5::Handle sspace(H5Dget_space(stats_));
  hsize_t sdims[2] = {0, 0};
  H5Sget_simple_extent_dims(sspace, sdims, nullptr);
  num_stats_ = sdims[1];
}

void RowWriter::write(long long row, const RowMatX3d& skin, const RowMatX3d& linear,
                      const std::vector<double>& stats, const std::string& reason, RowStatus status) {
  const std::size_t n = static_cast<std::size_t>(num_vertices_) * 3;
  if (stats.size() != num_stats_) throw std::logic_error("stats row has the wrong length");
  if (status == kDone && (skin.rows() != num_vertices_ || linear.rows() != num_vertices_))
    throw std::logic_error("result has " + std::to_string(skin.rows()) + " vertices, the file " +
                           std::to_string(num_vertices_));
  std::vector<float> buf(n, std::nanf(""));
  if (skin.rows() == num_vertices_) {
    for (std::size_t k = 0; k < n; ++k) buf[k] = static_cast<float>(skin.data()[k]);
  }
  write_row(positions_, row, H5T_NATIVE_FLOAT, buf.data(), "positions");
  std::fill(buf.begin(), buf.end(), std::nanf(""));
  if (linear.rows() == num_vertices_) {
    for (std::size_t k = 0; k < n; ++k) buf[k] = static_cast<float>(linear.data()[k]);
  }
  write_row(linear_, row, H5T_NATIVE_FLOAT, buf.data(), "linear");
  write_row(stats_, row, H5T_NATIVE_DOUBLE, stats.data(), "stats");
  char text[kReasonLength] = {};
  std::strncpy(text, reason.c_str(), kReasonLength - 1);
  h5::Handle rt = reason_type();
  write_row(reason_, row, rt, text, "reason");
  // Last: only now does the row count as done (a kill before this leaves it pending).
  const std::int8_t s = status;
  write_row(status_, row, H5T_NATIVE_INT8, &s, "status");
}

void RowWriter::copy_row_from(hid_t src, long long row) {
  const std::size_t n = static_cast<std::size_t>(num_vertices_) * 3;
  std::vector<float> pos(n), lin(n);
  std::vector<double> stats(num_stats_);
  char text[kReasonLength] = {};
  std::int8_t s = 0;
  h5::Handle rt = reason_type();
  h5::Handle p(H5Dopen2(src, "samples/positions", H5P_DEFAULT)), l(H5Dopen2(src, "samples/linear", H5P_DEFAULT)),
      st(H5Dopen2(src, "samples/stats", H5P_DEFAULT)), re(H5Dopen2(src, "samples/reason", H5P_DEFAULT)),
      su(H5Dopen2(src, "samples/status", H5P_DEFAULT));
  read_row(p, row, H5T_NATIVE_FLOAT, pos.data(), "positions");
  read_row(l, row, H5T_NATIVE_FLOAT, lin.data(), "linear");
  read_row(st, row, H5T_NATIVE_DOUBLE, stats.data(), "stats");
  read_row(re, row, rt, text, "reason");
  read_row(su, row, H5T_NATIVE_INT8, &s, "status");
  write_row(positions_, row, H5T_NATIVE_FLOAT, pos.data(), "positions");
  write_row(linear_, row, H5T_NATIVE_FLOAT, lin.data(), "linear");
  write_row(stats_, row, H5T_NATIVE_DOUBLE, stats.data(), "stats");
  write_row(reason_, row, rt, text, "reason");
  write_row(status_, row, H5T_NATIVE_INT8, &s, "status");
}

void write_xdmf(const std::string& xmf_path, const std::string& h5_name, long long num_samples,
                int num_vertices, long long num_faces) {
  const std::string tmp = xmf_path + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream x(tmp);
    if (!x) throw std::runtime_error("cannot write " + tmp);
    const std::string N = std::to_string(num_samples), V = std::to_string(num_vertices),
                      F = std::to_string(num_faces);
    x << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
      << "<!-- softdeca sweep results: one grid per sample (time = row). Rows whose\n"
      << "     /samples/status is not 1 hold NaN or undefined positions. -->\n"
      << "<Xdmf Version=\"3.0\">\n<Domain>\n"
      << "<Grid Name=\"samples\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    auto slab = [&](long long i, const char* ds) {
      x << "    <DataItem ItemType=\"HyperSlab\" Dimensions=\"" << V << " 3\" Type=\"HyperSlab\">\n"
        << "     <DataItem Dimensions=\"3 3\" Format=\"XML\">" << i << " 0 0 1 1 1 1 " << V << " 3</DataItem>\n"
        << "     <DataItem Dimensions=\"" << N << " " << V << " 3\" NumberType=\"Float\" Precision=\"4\" Format=\"HDF\">"
        << h5_name << ":/samples/" << ds << "</DataItem>\n    </DataItem>\n";
    };
    for (long long i = 0; i < num_samples; ++i) {
      x << " <Grid Name=\"sample_" << i << "\" GridType=\"Uniform\">\n  <Time Value=\"" << i << "\"/>\n"
        << "  <Topology TopologyType=\"Triangle\" NumberOfElements=\"" << F << "\">\n"
        << "   <DataItem Dimensions=\"" << F << " 3\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">"
        << h5_name << ":/meta/skin_faces</DataItem>\n  </Topology>\n"
        << "  <Geometry GeometryType=\"XYZ\">\n";
      slab(i, "positions");
      x << "  </Geometry>\n  <Attribute Name=\"linear\" AttributeType=\"Vector\" Center=\"Node\">\n";
      slab(i, "linear");
      x << "  </Attribute>\n </Grid>\n";
    }
    x << "</Grid>\n</Domain>\n</Xdmf>\n";
  }
  fs::rename(tmp, xmf_path);
}

void check_same_physics(const std::string& file, const ResultsInfo& info, long long physics_version,
                        const std::string& physics_options, long long template_version, const std::string& other,
                        const std::string& action) {
  const auto version = [](long long v) {
    return std::to_string(v) + (v == 0 ? " (absent: written before the version was recorded)" : "");
  };
  if (info.physics_version != physics_version)
    throw InputError(file, "/meta/physics_version",
                     "is " + version(info.physics_version) + ", " + other + " " + std::to_string(physics_version) +
                         ": its rows were computed by other FEM code and must not mix; " + action);
  const auto options = [](const std::string& o) { return o.empty() ? std::string("none") : "'" + o + "'"; };
  if (info.physics_options != physics_options)
    throw InputError(file, "/meta/physics_options",
                     "is " + options(info.physics_options) + ", " + other + " " + options(physics_options) +
                         " (PETSc options that change the physics, docs/results-format.md): its rows must not mix; " +
                         action);
  if (info.template_version != template_version)
    throw InputError(file, "/meta/template_version",
                     "is " + version(info.template_version) + ", " + other + " " + std::to_string(template_version) +
                         ": its rows were computed on another template; " + action);
}

std::string compare_results(const std::string& a, const std::string& b, bool done_only) {
  const ResultsInfo ia = inspect_results(a), ib = inspect_results(b);
  if (ia.spec_hash != ib.spec_hash) return "spec hashes differ (" + ia.spec_hash + " vs " + ib.spec_hash + ")";
  if (ia.num_samples != ib.num_samples || ia.num_vertices != ib.num_vertices) return "sizes differ";
  h5::Handle fa = h5::open_file(a, false), fb = h5::open_file(b, false);
  struct Item { const char* name; hid_t type; std::size_t bytes; };
  const std::size_t V3 = static_cast<std::size_t>(ia.num_vertices) * 3;
  h5::Handle rt = reason_type();
  const Item items[] = {{"samples/params", H5T_NATIVE_DOUBLE, 0}, {"samples/weights", H5T_NATIVE_DOUBLE, 52 * 8},
                        {"samples/positions", H5T_NATIVE_FLOAT, V3 * 4}, {"samples/linear", H5T_NATIVE_FLOAT, V3 * 4},
                        {"samples/reason", rt, kReasonLength}, {"samples/status", H5T_NATIVE_INT8, 1}};
  for (const Item& it : items) {
    h5::Handle da = open_dataset(fa, it.name, a), db = open_dataset(fb, it.name, b);
    std::size_t bytes = it.bytes;
    if (bytes == 0) {  // params: P columns
      h5::Handle sp(H5Dget_space(da));
      hsize_t dims[2] = {0, 0};
      H5Sget_simple_extent_dims(sp, dims, nullptr);
      bytes = dims[1] * 8;
    }
    std::vector<char> ra(bytes), rb(bytes);
    for (long long row = 0; row < ia.num_samples; ++row) {
      if (done_only && ia.status[row] != kDone) continue;
      read_row(da, row, it.type, ra.data(), it.name);
      read_row(db, row, it.type, rb.data(), it.name);
      if (std::memcmp(ra.data(), rb.data(), bytes) != 0)
        return std::string(it.name) + " differs at row " + std::to_string(row);
    }
  }
  return "";
}

ResultsInfo merge_results(const std::vector<std::string>& inputs, const std::string& output) {
  if (inputs.empty()) throw InputError("", "inputs", "no results files to merge");
  if (fs::exists(output)) throw InputError(output, "--out", "exists (merge never overwrites)");
  std::vector<ResultsInfo> infos;
  for (const auto& in : inputs) infos.push_back(inspect_results(in));
  for (std::size_t k = 1; k < infos.size(); ++k) {
    if (infos[k].spec_hash != infos[0].spec_hash)
      throw InputError(inputs[k], "/meta/spec_hash", "is " + infos[k].spec_hash + ", " + inputs[0] + " has " +
                                                         infos[0].spec_hash + " (results of different specs)");
    if (infos[k].num_samples != infos[0].num_samples || infos[k].num_vertices != infos[0].num_vertices)
      throw InputError(inputs[k], "/meta", "sample or vertex count differs from " + inputs[0]);
    check_same_physics(inputs[k], infos[k], infos[0].physics_version, infos[0].physics_options,
                       infos[0].template_version, inputs[0] + " has", "refusing to merge (nothing written)");
  }
  const std::string tmp = output + ".merging." + std::to_string(::getpid());
  // Removes the temporary file on every way out but the final rename (which consumes it).
  struct RemoveTemporary {
    const std::string& path;
    ~RemoveTemporary() {
      std::error_code ec;
      fs::remove(path, ec);
    }
  } cleanup{tmp};
  ResultsInfo merged = infos[0];
  {
    // The first input gives the layout (H5Ocopy keeps chunking, fill values and attributes).
    h5::Handle first = h5::open_file(inputs[0], false);
    h5::Handle out = h5::create_file(tmp);
    h5::check(H5Ocopy(first, "meta", out, "meta", H5P_DEFAULT, H5P_DEFAULT), "copy /meta");
    h5::check(H5Ocopy(first, "samples", out, "samples", H5P_DEFAULT, H5P_DEFAULT), "copy /samples");
    const bool identities = merged.format_version >= 2;
    if (identities) h5::check(H5Ocopy(first, "identities", out, "identities", H5P_DEFAULT, H5P_DEFAULT), "copy /identities");
    RowWriter writer(out);
    const std::size_t n = static_cast<std::size_t>(merged.num_vertices) * 3;
    std::vector<float> a(n), b(n);
    for (std::size_t k = 1; k < inputs.size(); ++k) {
      h5::Handle src = h5::open_file(inputs[k], false);
      if (identities && infos[k].format_version >= 2) {
        IdentityWriter identity_writer(out);
        for (std::size_t i = 0; i < merged.identity_status.size() && i < infos[k].identity_status.size(); ++i)
          if (merged.identity_status[i] == 0 && infos[k].identity_status[i] == 1) {
            identity_writer.copy_from(src, static_cast<int>(i));
            merged.identity_status[i] = 1;
          }
      }
      h5::Handle sp(H5Dopen2(src, "samples/positions", H5P_DEFAULT)), op(H5Dopen2(out, "samples/positions", H5P_DEFAULT));
      for (long long row = 0; row < merged.num_samples; ++row) {
        const auto s = infos[k].status[row];
        if (s == kPending) continue;
        if (merged.status[row] == kPending) {
          writer.copy_row_from(src, row);
          merged.status[row] = s;
        } else if (s == kDone && merged.status[row] == kDone) {
          read_row(sp, row, H5T_NATIVE_FLOAT, a.data(), "positions");
          read_row(op, row, H5T_NATIVE_FLOAT, b.data(), "positions");
          if (std::memcmp(a.data(), b.data(), n * sizeof(float)) != 0)
            throw InputError(inputs[k], "/samples/positions", "row " + std::to_string(row) +
                                                                  " is done in two inputs with different values");
        }
      }
    }
    h5::check(H5Fflush(out, H5F_SCOPE_GLOBAL), "flush " + tmp);
  }
  fs::rename(tmp, output);
  return merged;
}

}  // namespace softdeca::sweep
