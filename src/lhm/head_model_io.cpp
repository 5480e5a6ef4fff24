// model.h5: the machine-readable layered head model. Layout documented in docs/model-format.md.
#include <cmath>
#include <filesystem>

#include "core/error.hpp"
#include "core/h5.hpp"
#include "lhm/head_model.hpp"
#include "lhm/pipeline.hpp"

namespace fs = std::filesystem;

namespace softdeca::lhm {
namespace {

void write_tri(hid_t f, const std::string& group, const TriMesh& m) {
  h5::write_eigen(f, group + "/V", m.V);
  h5::write_eigen(f, group + "/F", m.F);
}

}  // namespace

void save_model(const HeadModel& model, const fs::path& dir) {
  fs::create_directories(dir);
  const std::string file = (dir / "model.h5").string();
  h5::Handle f = h5::create_file(file);
  h5::write_attr(f, "format", std::string("softdeca-lhm"));
  h5::write_attr(f, "template_version", static_cast<long long>(kTemplateVersion));
  h5::write_attr(f, "identity", model.identity);
  h5::write_attr(f, "units", std::string("mm"));
  h5::write_attr(f, "level", static_cast<long long>(model.level));

  write_tri(f, "skin", model.skin);
  write_tri(f, "eyes", model.eyes);
  write_tri(f, "skull", model.skull);
  h5::write_eigen(f, "skull/part", model.skull_part);
  write_tri(f, "muscles", model.muscles);
  write_tri(f, "wraps/skin", model.skin_wrap);
  write_tri(f, "wraps/muscle", model.muscle_wrap);
  write_tri(f, "wraps/skull", model.skull_wrap);
  h5::write_eigen(f, "wraps/skull_part", model.skull_wrap_part);

  {
    std::vector<std::string> names, groups;
    Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor> ends(model.muscle_table.size(), 6);
    Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> info(model.muscle_table.size(), 3);
    for (std::size_t i = 0; i < model.muscle_table.size(); ++i) {
      const Muscle& m = model.muscle_table[i];
      names.push_back(m.name);
      groups.push_back(m.group);
      ends.row(i) << m.origin.transpose(), m.insertion.transpose();
      info.row(i) << m.side, m.first_face, m.num_faces;
    }
    h5::write_strings(f, "muscles/names", names);
    h5::write_strings(f, "muscles/groups", groups);
    h5::write_eigen(f, "muscles/origin_insertion", ends);
    h5::write_eigen(f, "muscles/side_first_count", info);
  }

  const TetLayers& t = model.tets;
  h5::Handle tg = h5::ensure_group(f, "tets");
  h5::write_attr(tg, "layers_per_tissue", static_cast<long long>(t.layers_per_tissue));
  h5::write_eigen(f, "tets/V", t.mesh.V);
  h5::write_eigen(f, "tets/T", t.mesh.T);
  h5::write_eigen(f, "tets/region", t.region);
  h5::write_eigen(f, "tets/muscle", t.muscle);
  h5::write_eigen(f, "tets/fibre", t.fibre);
  h5::write_eigen(f, "tets/layer", t.layer);
  h5::write_eigen(f, "tets/node_class", t.node_class);

  h5::write_eigen(f, "embedding/tet", model.embedding.tet);
  h5::write_eigen(f, "embedding/bary", model.embedding.bary);
  h5::write_eigen(f, "embedding/dist", model.embedding.dist);

  {
    std::vector<std::string> names;
    Eigen::VectorXi idx(model.landmarks.size());
    RowMatX3d sp(model.landmarks.size(), 3);
    for (std::size_t i = 0; i < model.landmarks.size(); ++i) {
      names.push_back(model.landmarks[i].name);
      idx(i) = model.landmarks[i].skin_vertex;
      sp.row(i) = model.landmarks[i].skull_point.transpose();
    }
    h5::write_strings(f, "landmarks/names", names);
    h5::write_eigen(f, "landmarks/skin_vertex", idx);
    h5::write_eigen(f, "landmarks/skull_point", sp);
  }

  {
    const Blendshapes& b = model.blendshapes;
    h5::write_strings(f, "blendshapes/names", b.names);
    const Eigen::Index nv = model.skin.V.rows();
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> all(b.deltas.size(), nv * 3);
    for (std::size_t i = 0; i < b.deltas.size(); ++i) {
      if (b.deltas[i].rows() != nv) throw std::logic_error("blendshape delta has the wrong vertex count");
      all.row(i) = Eigen::Map<const Eigen::RowVectorXd>(b.deltas[i].data(), nv * 3);
    }
    h5::write_eigen(f, "blendshapes/deltas", all);
  }
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> jaw;
  jaw << model.jaw_pivot.transpose(), model.jaw_axis.transpose();
  h5::write_eigen(f, "jaw/pivot_axis", jaw);
}

namespace {

using MatD = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatI = Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Every dataset is read through the helpers below, which check its shape (and, for doubles,
// that every value is finite) before anything is copied into the fixed-width Eigen types of
// HeadModel, and every index is range-checked before any later stage uses it: a bad model.h5 is
// an InputError(file, "/dataset", "expected ...") instead of an out-of-bounds read. Names are
// absolute HDF5 paths ("/tets/T"), as they appear in `h5dump`.

std::string shape_text(Eigen::Index rows, Eigen::Index cols) {
  return std::to_string(rows) + " x " + std::to_string(cols);
}

/// A `rows` (any when < 0) by `cols` dataset; `shape` names the expected shape ("#T x 4").
template <class Mat>
void check_shape(const Mat& m, Eigen::Index rows, Eigen::Index cols, const std::string& shape,
                 const std::string& file, const std::string& name) {
  if ((rows >= 0 && m.rows() != rows) || m.cols() != cols)
    throw InputError(file, name, "expected " + shape + (rows >= 0 ? " = " + shape_text(rows, cols) : "") +
                                     ", found " + shape_text(m.rows(), m.cols()));
}

MatD read_d(hid_t f, const std::string& name, const std::string& file, Eigen::Index rows, Eigen::Index cols,
            const std::string& shape) {
  MatD m = h5::read_matrix_d(f, name, file);
  check_shape(m, rows, cols, shape, file, name);
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    if (!m.row(i).allFinite())
      throw InputError(file, name, "row " + std::to_string(i) + " is NaN or infinite (expected finite values)");
  return m;
}

MatI read_i(hid_t f, const std::string& name, const std::string& file, Eigen::Index rows, Eigen::Index cols,
            const std::string& shape) {
  MatI m = h5::read_matrix_i(f, name, file);
  check_shape(m, rows, cols, shape, file, name);
  return m;
}

/// Every entry of `m` in lo..hi; `meaning` says what the values are ("node index into /tets/V").
void check_range(const MatI& m, long long lo, long long hi, const std::string& meaning, const std::string& file,
                 const std::string& name) {
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j)
      if (m(i, j) < lo || m(i, j) > hi)
        throw InputError(file, name, "row " + std::to_string(i) + " holds " + std::to_string(m(i, j)) +
                                         " (expected " + meaning + " in " + std::to_string(lo) + ".." +
                                         std::to_string(hi) + ")");
}

Eigen::VectorXi to_vector(const MatI& m) { return Eigen::Map<const Eigen::VectorXi>(m.data(), m.rows()); }

/// An int vector of `n` entries (any when < 0), each in lo..hi.
Eigen::VectorXi read_ids(hid_t f, const std::string& name, const std::string& file, Eigen::Index n,
                         const std::string& count, long long lo, long long hi, const std::string& meaning) {
  const MatI m = read_i(f, name, file, n, 1, count);
  check_range(m, lo, hi, meaning, file, name);
  return to_vector(m);
}

/// A 1-D list of `n` strings (any when < 0).
std::vector<std::string> read_names(hid_t f, const std::string& name, const std::string& file, long long n,
                                    const std::string& count) {
  if (!h5::exists(f, name)) throw InputError(file, name, "dataset missing");
  {
    h5::Handle ds(H5Dopen2(f, name.c_str(), H5P_DEFAULT));
    h5::Handle space(ds.valid() ? H5Dget_space(ds) : -1);
    if (!space.valid() || H5Sget_simple_extent_ndims(space) != 1)
      throw InputError(file, name, "expected a 1-D list of strings");
  }
  std::vector<std::string> names = h5::read_strings(f, name, file);
  if (n >= 0 && static_cast<long long>(names.size()) != n)
    throw InputError(file, name, "expected " + count + " = " + std::to_string(n) + " strings, found " +
                                     std::to_string(names.size()));
  return names;
}

/// A surface group: V #V x 3 finite, F #F x 3 indices into V.
TriMesh read_tri(hid_t f, const std::string& group, const std::string& file) {
  TriMesh m;
  m.V = read_d(f, group + "/V", file, -1, 3, "#V x 3");
  const MatI F = read_i(f, group + "/F", file, -1, 3, "#F x 3");
  check_range(F, 0, m.V.rows() - 1, "vertex index into " + group + "/V", file, group + "/F");
  m.F = F;
  return m;
}

void read_surfaces(hid_t f, const std::string& file, HeadModel& m) {
  m.skin = read_tri(f, "/skin", file);
  m.eyes = read_tri(f, "/eyes", file);
  m.skull = read_tri(f, "/skull", file);
  m.skull_part = read_ids(f, "/skull/part", file, m.skull.V.rows(), "#skull.V", kCranium, kSpine,
                          "skull part");
  m.muscles = read_tri(f, "/muscles", file);
  m.skin_wrap = read_tri(f, "/wraps/skin", file);
  m.muscle_wrap = read_tri(f, "/wraps/muscle", file);
  m.skull_wrap = read_tri(f, "/wraps/skull", file);
  m.skull_wrap_part = read_ids(f, "/wraps/skull_part", file, m.skull_wrap.V.rows(), "#wraps/skull/V", kCranium,
                               kMandible, "skull part of a wrap vertex");
}

/// Muscle table: names, groups, ends, and side / face range (within /muscles/F) per muscle.
void read_muscle_table(hid_t f, const std::string& file, HeadModel& m) {
  const auto names = read_names(f, "/muscles/names", file, -1, "#M");
  const auto nm = static_cast<Eigen::Index>(names.size());
  const auto groups = read_names(f, "/muscles/groups", file, nm, "#M");
  const MatD ends = read_d(f, "/muscles/origin_insertion", file, nm, 6, "#M x 6");
  const MatI info = read_i(f, "/muscles/side_first_count", file, nm, 3, "#M x 3");
  const std::string field = "/muscles/side_first_count";
  check_range(info.col(0), -1, 1, "side", file, field);
  const Eigen::Index nf = m.muscles.F.rows();
  for (Eigen::Index i = 0; i < nm; ++i)
    if (info(i, 1) < 0 || info(i, 2) < 0 || info(i, 1) > nf - info(i, 2))
      throw InputError(file, field, "row " + std::to_string(i) + ": faces " + std::to_string(info(i, 1)) + " + " +
                                        std::to_string(info(i, 2)) + " (expected a face range within the " +
                                        std::to_string(nf) + " faces of /muscles/F)");
  for (Eigen::Index i = 0; i < nm; ++i) {
    Muscle mu;
    mu.name = names[i];
    mu.group = groups[i];
    mu.origin = ends.row(i).head<3>().transpose();
    mu.insertion = ends.row(i).tail<3>().transpose();
    mu.side = info(i, 0);
    mu.first_face = info(i, 1);
    mu.num_faces = info(i, 2);
    m.muscle_table.push_back(mu);
  }
}

/// Tet layers: nodes, tets (node indices), per-tet labels (region, muscle id or -1, fibre,
/// radial layer 0..2K-1 for K layers per tissue) and per-node classes.
void read_tets(hid_t f, const std::string& file, HeadModel& m) {
  TetLayers& t = m.tets;
  {
    h5::Handle tg(h5::exists(f, "/tets") ? H5Gopen2(f, "/tets", H5P_DEFAULT) : -1);
    if (!tg.valid()) throw InputError(file, "/tets", "group missing");
    const long long k = h5::read_attr_int(tg, "layers_per_tissue", file);
    if (k < 1 || k > 8) throw InputError(file, "/tets/layers_per_tissue", "is " + std::to_string(k) + " (expected 1..8)");
    t.layers_per_tissue = static_cast<int>(k);
  }
  t.mesh.V = read_d(f, "/tets/V", file, -1, 3, "#N x 3");
  const Eigen::Index nn = t.mesh.V.rows();
  const MatI T = read_i(f, "/tets/T", file, -1, 4, "#T x 4");
  check_range(T, 0, nn - 1, "node index into /tets/V", file, "/tets/T");
  t.mesh.T = T;
  const Eigen::Index nt = T.rows();
  t.region = read_ids(f, "/tets/region", file, nt, "#T", kFat, kMuscleLayer, "region");
  t.muscle = read_ids(f, "/tets/muscle", file, nt, "#T", -1, static_cast<long long>(m.muscle_table.size()) - 1,
                      "muscle index into /muscles/names or -1");
  t.fibre = read_d(f, "/tets/fibre", file, nt, 3, "#T x 3");
  t.layer = read_ids(f, "/tets/layer", file, nt, "#T", 0, 2LL * t.layers_per_tissue - 1,
                     "radial layer for layers_per_tissue " + std::to_string(t.layers_per_tissue));
  t.node_class = read_ids(f, "/tets/node_class", file, nn, "#N", kFreeNode, kMandibleNode, "node class");
}

// Barycentric rows. embed_skin() stores either the coordinates of a vertex located inside its
// tet (slack 1e-12) or clamped-to->=0 and renormalised ones, so each row sums to 1 up to a few
// ulps (|b| <= 1: rounding ~1e-15) and no coordinate is below -1e-12. 1e-6 is far above that
// rounding and far below any error that matters (1e-6 of a ~mm tet edge is a nm).
constexpr double kBaryTolerance = 1e-6;

/// Skin embedding: tet per skin vertex (index into /tets/T), barycentric coordinates in [0, 1]
/// summing to 1, distance >= 0.
void read_embedding(hid_t f, const std::string& file, HeadModel& m) {
  const Eigen::Index ns = m.skin.V.rows();
  m.embedding.tet = read_ids(f, "/embedding/tet", file, ns, "#S", 0, m.tets.mesh.T.rows() - 1,
                             "tet index into /tets/T");
  const MatD bary = read_d(f, "/embedding/bary", file, ns, 4, "#S x 4");
  for (Eigen::Index i = 0; i < ns; ++i) {
    const double sum = bary.row(i).sum();
    if (std::abs(sum - 1.0) > kBaryTolerance || bary.row(i).minCoeff() < -kBaryTolerance ||
        bary.row(i).maxCoeff() > 1.0 + kBaryTolerance)
      throw InputError(file, "/embedding/bary", "row " + std::to_string(i) + " sums to " + std::to_string(sum) +
                                                    " (expected barycentric coordinates in 0..1 summing to 1 within 1e-6)");
  }
  m.embedding.bary = bary;
  const MatD d = read_d(f, "/embedding/dist", file, ns, 1, "#S");
  if (ns && d.minCoeff() < 0) throw InputError(file, "/embedding/dist", "negative distance (expected >= 0 mm)");
  m.embedding.dist = Eigen::Map<const Eigen::VectorXd>(d.data(), d.rows());
  m.embedding.num_outside = static_cast<int>((m.embedding.dist.array() > 0).count());
  m.embedding.max_outside_distance = ns ? m.embedding.dist.maxCoeff() : 0.0;
}

/// Landmarks: names, skin vertex (index into /skin/V), skull point.
void read_landmarks(hid_t f, const std::string& file, HeadModel& m) {
  const auto names = read_names(f, "/landmarks/names", file, -1, "#L");
  const auto nl = static_cast<Eigen::Index>(names.size());
  const Eigen::VectorXi idx = read_ids(f, "/landmarks/skin_vertex", file, nl, "#L", 0, m.skin.V.rows() - 1,
                                       "vertex index into /skin/V");
  const MatD sp = read_d(f, "/landmarks/skull_point", file, nl, 3, "#L x 3");
  for (Eigen::Index i = 0; i < nl; ++i) m.landmarks.push_back({names[i], idx(i), sp.row(i).transpose()});
}

/// Blendshapes: none (a model without a rig) or the 52 ARKit shapes in Apple's order, each row
/// of /blendshapes/deltas one shape's #S x 3 offsets.
void read_blendshapes(hid_t f, const std::string& file, HeadModel& m) {
  const Eigen::Index ns = m.skin.V.rows();
  m.blendshapes.names = read_names(f, "/blendshapes/names", file, -1, "52");
  const auto nb = static_cast<Eigen::Index>(m.blendshapes.names.size());
  if (nb != 0 && nb != 52)
    throw InputError(file, "/blendshapes/names", "has " + std::to_string(nb) + " names (expected the 52 ARKit names, or none)");
  for (Eigen::Index i = 0; i < nb; ++i)
    if (m.blendshapes.names[i] != arkit_names()[i])
      throw InputError(file, "/blendshapes/names", "entry " + std::to_string(i) + " is '" + m.blendshapes.names[i] +
                                                       "' (expected '" + arkit_names()[i] + "': ARKit names in Apple's order)");
  if (nb == 0) return;
  const MatD all = read_d(f, "/blendshapes/deltas", file, nb, ns * 3, "52 x 3#S");
  for (Eigen::Index i = 0; i < nb; ++i) m.blendshapes.deltas.push_back(Eigen::Map<const RowMatX3d>(all.row(i).data(), ns, 3));
}

/// Jaw: condyle midpoint and unit condyle axis.
void read_jaw(hid_t f, const std::string& file, HeadModel& m) {
  const MatD jaw = read_d(f, "/jaw/pivot_axis", file, 2, 3, "2 x 3");
  m.jaw_pivot = jaw.row(0).transpose();
  m.jaw_axis = jaw.row(1).transpose();
  if (std::abs(m.jaw_axis.norm() - 1.0) > 1e-6)
    throw InputError(file, "/jaw/pivot_axis", "axis (row 1) has length " + std::to_string(m.jaw_axis.norm()) +
                                                  " (expected a unit vector)");
}

}  // namespace

HeadModel load_model(const fs::path& dir) {
  const fs::path path = dir / "model.h5";
  const std::string file = path.string();
  if (!fs::exists(path))
    throw InputError(file, "", "no layered head model here (run `softdeca template` or `softdeca fit`)");
  h5::Handle f = h5::open_file(file, false);
  const std::string format = h5::read_attr_string(f, "format", file);
  if (format != "softdeca-lhm") throw InputError(file, "format", "is '" + format + "' (expected softdeca-lhm)");
  const long long version = h5::read_attr_int(f, "template_version", file);
  if (version != kTemplateVersion)
    throw InputError(file, "template_version", "is " + std::to_string(version) + " (this build reads " +
                                                   std::to_string(kTemplateVersion) + "; regenerate the model)");
  HeadModel m;
  m.identity = h5::read_attr_string(f, "identity", file);
  const long long level = h5::read_attr_int(f, "level", file);
  if (level < 1 || level > 6) throw InputError(file, "level", "is " + std::to_string(level) + " (expected 1..6)");
  m.level = static_cast<int>(level);
  // In dependency order: later ranges refer to earlier sizes (#S, #M, #T).
  read_surfaces(f, file, m);
  read_muscle_table(f, file, m);
  read_tets(f, file, m);
  read_embedding(f, file, m);
  read_landmarks(f, file, m);
  read_blendshapes(f, file, m);
  read_jaw(f, file, m);
  return m;
}

}  // namespace softdeca::lhm
