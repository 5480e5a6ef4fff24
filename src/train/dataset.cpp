// Reading sweep results files into a training data set (schema: docs/results-format.md).
#include "train/dataset.hpp"

#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "core/error.hpp"
#include "core/h5.hpp"
#include "core/log.hpp"

namespace softdeca::train {
namespace {

/// /meta/local_material_maps/NAME of an open results file as V values (empty where absent).
std::vector<double> read_map(hid_t file, const char* name, int V, const std::string& path) {
  const std::string at = std::string("meta/local_material_maps/") + name;
  if (!h5::exists(file, "meta/local_material_maps") || !h5::exists(file, at)) return {};
  const auto m = h5::read_matrix_d(file, at, path);
  if (m.size() != V || m.cols() != 1)
    throw InputError(path, "/" + at, "expected " + std::to_string(V) + " values (one per skin vertex), got " +
                                         std::to_string(m.size()));
  return std::vector<double>(m.data(), m.data() + m.size());
}

/// Reads `count` rows of a float32 dataset of shape (N, rest...) starting at `row`, flattened.
void read_f32_rows(hid_t dset, hsize_t row, hsize_t count, float* out, const std::string& file,
                   const std::string& name) {
  h5::Handle space(H5Dget_space(dset));
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(rank), start(rank, 0), cnt(rank);
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  if (row + count > dims[0]) throw InputError(file, name, "row out of range (truncated dataset?)");
  start[0] = row;
  cnt = dims;
  cnt[0] = count;
  h5::check(H5Sselect_hyperslab(space, H5S_SELECT_SET, start.data(), nullptr, cnt.data(), nullptr), name);
  hsize_t n = 1;
  for (int i = 0; i < rank; ++i) n *= cnt[i];
  h5::Handle mem(H5Screate_simple(1, &n, nullptr));
  if (H5Dread(dset, H5T_NATIVE_FLOAT, mem, space, H5P_DEFAULT, out) < 0)
    throw InputError(file, name, "unreadable rows (expected float32 data)");
}

h5::Handle open_dataset(hid_t file, const std::string& name, const std::string& path) {
  if (!h5::exists(file, name)) throw InputError(path, name, "missing (expected a softdeca results file)");
  return h5::Handle(H5Dopen2(file, name.c_str(), H5P_DEFAULT));
}

/// Expected element count of a dataset: InputError unless dims == `want`.
void check_dims(hid_t dset, const std::vector<hsize_t>& want, const std::string& path, const std::string& name) {
  h5::Handle space(H5Dget_space(dset));
  std::vector<hsize_t> dims(H5Sget_simple_extent_ndims(space));
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  if (dims != want) throw InputError(path, name, "unexpected shape (expected it to match /meta)");
}

/// Fallback rig of one identity from its linear-rig rows.
///   W  n by 52 weights, L  n by 3V linear positions of the same rows
/// Neutral = L of a row with w = 0; deltas D solve W D = L - 1 neutral^T with minimum norm
/// (complete orthogonal decomposition of W): they reproduce every given row, not the true rig.
IdentityData reconstruct_rig(const std::string& name, const MatXd& W, const MatXf& L, const std::string& file) {
  int zero_row = -1;
  for (int r = 0; r < W.rows() && zero_row < 0; ++r)
    if (W.row(r).cwiseAbs().maxCoeff() == 0.0) zero_row = r;
  if (zero_row < 0)
    throw InputError(file, "/identities", "missing, and identity '" + name +
                     "' has no done row with all-zero weights to take its neutral from (expected format_version 2 "
                     "or a neutral expression)");
  IdentityData id;
  id.name = name;
  id.neutral = L.row(zero_row).transpose();
  const MatXd rhs = (L.cast<double>().rowwise() - id.neutral.cast<double>().transpose());
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(W);
  id.deltas = cod.solve(Eigen::MatrixXd(rhs)).cast<float>();
  id.source = "reconstructed from /samples/linear (neutral: a zero-weight row; deltas: minimum-norm fit)";
  return id;
}

struct FileRows {
  MatXd weights, params;
  std::vector<int> identity;  // file-local
  std::vector<long long> rows;
};

}  // namespace

Dataset load_results(const std::vector<std::string>& files) {
  h5::silence_errors();
  Dataset ds;
  std::map<std::string, int> identity_index;
  std::vector<MatXd> weight_blocks, param_blocks;
  std::vector<MatXf> pos_blocks, lin_blocks;
  std::vector<int> ids, mats;
  for (const std::string& path : files) {
    if (!std::filesystem::is_regular_file(path)) throw InputError(path, "", "no such file (expected a results .h5)");
    h5::Handle file = h5::open_file(path, false);
    if (!h5::exists(file, "meta")) throw InputError(path, "/meta", "missing (expected a softdeca results file)");
    h5::Handle meta(H5Gopen2(file, "meta", H5P_DEFAULT));
    if (h5::read_attr_string(meta, "format", path) != "softdeca-sweep-results")
      throw InputError(path, "/meta/format", "expected softdeca-sweep-results");
    const int V = static_cast<int>(h5::read_attr_int(meta, "num_vertices", path));
    const auto faces = h5::read_matrix_i(file, "meta/skin_faces", path);
    const auto shapes = h5::read_strings(meta, "blendshape_names", path);
    const auto params = h5::read_strings(meta, "param_names", path);
    const auto names = h5::read_strings(meta, "identity_names", path);
    const auto stats_cols = h5::read_strings(meta, "stats_columns", path);
    if (shapes.size() != 52) throw InputError(path, "/meta/blendshape_names", "expected 52 names");
    if (faces.cols() != 3 || faces.rows() == 0 || faces.minCoeff() < 0 || faces.maxCoeff() >= V)
      throw InputError(path, "/meta/skin_faces", "expected F by 3 indices < num_vertices");
    // Rows of different FEM code or templates are different functions of the same inputs: one
    // network cannot fit both (an L3 set of two code versions trained to 0.60 of the linear rig's
    // error, one version's rows alone to 0.22; docs/training.md "Data").
    const auto same_version = [&](const char* name, long long& first) {
      const long long v = h5::read_attr_int_or(meta, name, 0, path);
      if (ds.files.empty()) first = v;
      else if (v != first)
        throw InputError(path, std::string("/meta/") + name,
                         "is " + std::to_string(v) + ", " + ds.files[0] + " has " + std::to_string(first) +
                             " (expected results of one FEM version and template; 0 = written before it was recorded)");
    };
    same_version("physics_version", ds.physics_version);
    const std::string options = h5::read_attr_string_or(meta, "physics_options", "", path);
    if (ds.files.empty()) ds.physics_options = options;
    else if (options != ds.physics_options)
      throw InputError(path, "/meta/physics_options",
                       "is '" + options + "', " + ds.files[0] + " has '" + ds.physics_options +
                           "' (expected results of one physics: these PETSc options change it)");
    same_version("template_version", ds.template_version);
    if (ds.files.empty()) {
      ds.num_vertices = V;
      ds.faces = faces;
      ds.blendshape_names = shapes;
      ds.param_names = params;
    } else if (V != ds.num_vertices || faces.rows() != ds.faces.rows() ||
               !(MatX3i(faces).array() == ds.faces.array()).all() || shapes != ds.blendshape_names ||
               params != ds.param_names) {
      throw InputError(path, "/meta", "vertices, faces, blendshape or parameter names differ from " + ds.files[0] +
                       " (expected results of one template topology)");
    }
    // The fixed per-vertex maps: rows of other maps are other functions of the same parameters.
    {
      std::vector<double> youngs = read_map(file, "youngs_factor", V, path), strength = read_map(file, "strength_factor", V, path);
      std::string map_file;
      if (h5::exists(file, "meta/local_material_maps")) {
        h5::Handle mg(H5Gopen2(file, "meta/local_material_maps", H5P_DEFAULT));
        map_file = h5::read_attr_string(mg, "file", path);
      }
      if (ds.files.empty()) {
        ds.youngs_map = std::move(youngs), ds.strength_map = std::move(strength), ds.map_file = map_file;
      } else if (youngs != ds.youngs_map || strength != ds.strength_map) {
        const auto name = [](const std::string& f) { return f.empty() ? std::string("none") : f; };
        throw InputError(path, "/meta/local_material_maps",
                         "per-vertex material maps (" + name(map_file) + ") differ from " + ds.files[0] + "'s (" +
                             name(ds.map_file) + "; expected the same maps in every file: the rows' parameters "
                             "do not say which map they ran with)");
      }
    }
    ds.files.push_back(path);
    const auto valid_col = std::find(stats_cols.begin(), stats_cols.end(), "valid");
    if (valid_col == stats_cols.end()) throw InputError(path, "/meta/stats_columns", "expected a 'valid' column");
    const auto status = h5::read_matrix_i(file, "samples/status", path);
    const auto stats = h5::read_matrix_d(file, "samples/stats", path);
    const auto weights = h5::read_matrix_d(file, "samples/weights", path);
    const auto sample_params = h5::read_matrix_d(file, "samples/params", path);
    const auto identity = h5::read_matrix_i(file, "samples/identity", path);
    const long long N = status.rows();
    if (weights.rows() != N || weights.cols() != 52 || sample_params.rows() != N ||
        sample_params.cols() != static_cast<long>(params.size()) || identity.rows() != N || stats.rows() != N)
      throw InputError(path, "/samples", "row counts or columns differ (expected N rows everywhere)");
    h5::Handle pos = open_dataset(file, "samples/positions", path);
    h5::Handle lin = open_dataset(file, "samples/linear", path);
    check_dims(pos, {hsize_t(N), hsize_t(V), 3}, path, "/samples/positions");
    check_dims(lin, {hsize_t(N), hsize_t(V), 3}, path, "/samples/linear");
    ds.rows_in_files += N;

    // Rows: done ones (for rigs) and the usable ones (training).
    const int col = static_cast<int>(valid_col - stats_cols.begin());
    std::vector<long long> done, usable;
    for (long long r = 0; r < N; ++r) {
      if (status(r, 0) != 1) { ++ds.rows_not_done; continue; }
      const int i = identity(r, 0);
      if (i < 0 || i >= static_cast<int>(names.size()))
        throw InputError(path, "/samples/identity", "index out of range (expected < #identity_names)");
      done.push_back(r);
      if (stats(r, col) == 1.0) usable.push_back(r); else ++ds.rows_not_valid;
    }

    // Identity rigs of this file for the identities with usable rows.
    const bool has_rigs = h5::exists(file, "identities/neutral") && h5::exists(file, "identities/deltas");
    std::vector<int> local_to_global(names.size(), -1);
    for (long long r : usable) {
      const int i = identity(r, 0);
      if (local_to_global[i] >= 0) continue;
      auto it = identity_index.find(names[i]);
      if (it != identity_index.end()) { local_to_global[i] = it->second; continue; }
      IdentityData rig;
      bool written = has_rigs;
      if (has_rigs && h5::exists(file, "identities/status"))
        written = h5::read_matrix_i(file, "identities/status", path)(i, 0) == 1;
      if (written) {
        h5::Handle nd(H5Dopen2(file, "identities/neutral", H5P_DEFAULT));
        h5::Handle dd(H5Dopen2(file, "identities/deltas", H5P_DEFAULT));
        check_dims(nd, {hsize_t(names.size()), hsize_t(V), 3}, path, "/identities/neutral");
        check_dims(dd, {hsize_t(names.size()), 52, hsize_t(V), 3}, path, "/identities/deltas");
        rig.name = names[i];
        rig.neutral.resize(3 * V);
        rig.deltas.resize(52, 3 * V);
        read_f32_rows(nd, i, 1, rig.neutral.data(), path, "/identities/neutral");
        read_f32_rows(dd, i, 1, rig.deltas.data(), path, "/identities/deltas");
        rig.source = "/identities";
      } else {
        std::vector<long long> rows;
        for (long long r : done) if (identity(r, 0) == i) rows.push_back(r);
        MatXd W(rows.size(), 52);
        MatXf L(rows.size(), 3 * V);
        for (std::size_t k = 0; k < rows.size(); ++k) {
          W.row(k) = weights.row(rows[k]);
          read_f32_rows(lin, rows[k], 1, L.row(k).data(), path, "/samples/linear");
        }
        rig = reconstruct_rig(names[i], W, L, path);
      }
      if (!rig.neutral.allFinite() || !rig.deltas.allFinite())
        throw InputError(path, "/identities", "identity '" + names[i] + "': non-finite rig values (expected finite mm)");
      local_to_global[i] = static_cast<int>(ds.identities.size());
      identity_index[names[i]] = local_to_global[i];
      ds.identities.push_back(std::move(rig));
    }

    // Usable rows: weights, material (distinct parameter rows), positions, linear.
    const long long n = static_cast<long long>(usable.size());
    MatXd W(n, 52);
    MatXf X(n, 3 * V), L(n, 3 * V);
    for (long long k = 0; k < n; ++k) {
      const long long r = usable[k];
      W.row(k) = weights.row(r);
      read_f32_rows(pos, r, 1, X.row(k).data(), path, "/samples/positions");
      read_f32_rows(lin, r, 1, L.row(k).data(), path, "/samples/linear");
      if (!X.row(k).allFinite() || !L.row(k).allFinite())
        throw InputError(path, "/samples/positions", "row " + std::to_string(r) + " is done and valid but not finite");
      ids.push_back(local_to_global[identity(r, 0)]);
      int m = -1;
      for (int j = 0; j < ds.materials.rows() && m < 0; ++j)
        if (ds.materials.row(j) == sample_params.row(r)) m = j;
      if (m < 0) {
        m = static_cast<int>(ds.materials.rows());
        ds.materials.conservativeResize(m + 1, sample_params.cols());
        ds.materials.row(m) = sample_params.row(r);
      }
      mats.push_back(m);
      ds.row_file.push_back(path);
      ds.row_index.push_back(r);
    }
    weight_blocks.push_back(W);
    pos_blocks.push_back(std::move(X));
    lin_blocks.push_back(std::move(L));
  }
  const long long n = static_cast<long long>(ids.size());
  if (n == 0)
    throw InputError(files.empty() ? "" : files[0], "/samples/status",
                     "no usable row (expected rows with status 1 and stats valid 1)");
  ds.weights.resize(n, 52);
  ds.positions.resize(n, ds.vertices3());
  ds.linear.resize(n, ds.vertices3());
  long long at = 0;
  for (std::size_t b = 0; b < weight_blocks.size(); ++b) {
    const long long m = weight_blocks[b].rows();
    ds.weights.middleRows(at, m) = weight_blocks[b];
    ds.positions.middleRows(at, m) = pos_blocks[b];
    ds.linear.middleRows(at, m) = lin_blocks[b];
    at += m;
  }
  ds.identity = std::move(ids);
  ds.material = std::move(mats);
  log::info("train: %lld usable rows of %lld (%lld not done, %lld not valid), %zu identities, %ld materials",
            n, ds.rows_in_files, ds.rows_not_done, ds.rows_not_valid, ds.identities.size(),
            static_cast<long>(ds.materials.rows()));
  return ds;
}

}  // namespace softdeca::train
