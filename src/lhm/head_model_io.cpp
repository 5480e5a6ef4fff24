// model.h5: the machine-readable layered head model. Layout documented in docs/model-format.md.
#include <filesystem>

#include "core/error.hpp"
#include "core/h5.hpp"
#include "lhm/head_model.hpp"

namespace fs = std::filesystem;

namespace softdeca::lhm {
namespace {

void write_tri(hid_t f, const std::string& group, const TriMesh& m) {
  h5::write_eigen(f, group + "/V", m.V);
  h5::write_eigen(f, group + "/F", m.F);
}

TriMesh read_tri(hid_t f, const std::string& group, const std::string& file) {
  TriMesh m;
  m.V = h5::read_matrix_d(f, group + "/V", file);
  m.F = h5::read_matrix_i(f, group + "/F", file);
  if (m.V.cols() != 3 || m.F.cols() != 3) throw InputError(file, group, "expected #V by 3 and #F by 3");
  if ((m.F.array() < 0).any() || (m.F.array() >= m.V.rows()).any())
    throw InputError(file, group + "/F", "vertex index out of range");
  if (!m.V.allFinite()) throw InputError(file, group + "/V", "NaN or infinite coordinate");
  return m;
}

Eigen::VectorXi read_vec_i(hid_t f, const std::string& name, const std::string& file, Eigen::Index n) {
  auto m = h5::read_matrix_i(f, name, file);
  if (m.cols() != 1 || (n >= 0 && m.rows() != n))
    throw InputError(file, name, "expected " + std::to_string(n) + " entries, found " + std::to_string(m.size()));
  return Eigen::Map<const Eigen::VectorXi>(m.data(), m.rows());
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
  m.level = static_cast<int>(h5::read_attr_int(f, "level", file));
  m.skin = read_tri(f, "skin", file);
  m.eyes = read_tri(f, "eyes", file);
  m.skull = read_tri(f, "skull", file);
  m.skull_part = read_vec_i(f, "skull/part", file, m.skull.V.rows());
  m.muscles = read_tri(f, "muscles", file);
  m.skin_wrap = read_tri(f, "wraps/skin", file);
  m.muscle_wrap = read_tri(f, "wraps/muscle", file);
  m.skull_wrap = read_tri(f, "wraps/skull", file);
  m.skull_wrap_part = read_vec_i(f, "wraps/skull_part", file, m.skull_wrap.V.rows());

  {
    auto names = h5::read_strings(f, "muscles/names", file);
    auto groups = h5::read_strings(f, "muscles/groups", file);
    auto ends = h5::read_matrix_d(f, "muscles/origin_insertion", file);
    auto info = h5::read_matrix_i(f, "muscles/side_first_count", file);
    if (groups.size() != names.size() || ends.rows() != static_cast<Eigen::Index>(names.size()) ||
        info.rows() != static_cast<Eigen::Index>(names.size()))
      throw InputError(file, "muscles", "tables disagree in length");
    for (std::size_t i = 0; i < names.size(); ++i) {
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

  TetLayers& t = m.tets;
  {
    h5::Handle tg(H5Gopen2(f, "tets", H5P_DEFAULT));
    if (!tg.valid()) throw InputError(file, "tets", "group missing");
    t.layers_per_tissue = static_cast<int>(h5::read_attr_int(tg, "layers_per_tissue", file));
  }
  t.mesh.V = h5::read_matrix_d(f, "tets/V", file);
  t.mesh.T = h5::read_matrix_i(f, "tets/T", file);
  const Eigen::Index nt = t.mesh.T.rows(), nn = t.mesh.V.rows();
  if ((t.mesh.T.array() < 0).any() || (t.mesh.T.array() >= nn).any())
    throw InputError(file, "tets/T", "node index out of range");
  t.region = read_vec_i(f, "tets/region", file, nt);
  t.muscle = read_vec_i(f, "tets/muscle", file, nt);
  t.fibre = h5::read_matrix_d(f, "tets/fibre", file);
  if (t.fibre.rows() != nt) throw InputError(file, "tets/fibre", "expected one row per tet");
  t.layer = read_vec_i(f, "tets/layer", file, nt);
  t.node_class = read_vec_i(f, "tets/node_class", file, nn);

  const Eigen::Index ns = m.skin.V.rows();
  m.embedding.tet = read_vec_i(f, "embedding/tet", file, ns);
  m.embedding.bary = h5::read_matrix_d(f, "embedding/bary", file);
  if (m.embedding.bary.rows() != ns) throw InputError(file, "embedding/bary", "expected one row per skin vertex");
  {
    auto d = h5::read_matrix_d(f, "embedding/dist", file);
    m.embedding.dist = Eigen::Map<const Eigen::VectorXd>(d.data(), d.rows());
    m.embedding.num_outside = static_cast<int>((m.embedding.dist.array() > 0).count());
    m.embedding.max_outside_distance = ns ? m.embedding.dist.maxCoeff() : 0.0;
  }

  {
    auto names = h5::read_strings(f, "landmarks/names", file);
    auto idx = read_vec_i(f, "landmarks/skin_vertex", file, static_cast<Eigen::Index>(names.size()));
    auto sp = h5::read_matrix_d(f, "landmarks/skull_point", file);
    for (std::size_t i = 0; i < names.size(); ++i)
      m.landmarks.push_back({names[i], idx(i), sp.row(i).transpose()});
  }

  m.blendshapes.names = h5::read_strings(f, "blendshapes/names", file);
  {
    auto all = h5::read_matrix_d(f, "blendshapes/deltas", file);
    if (all.rows() != static_cast<Eigen::Index>(m.blendshapes.names.size()) || (all.rows() && all.cols() != ns * 3))
      throw InputError(file, "blendshapes/deltas", "expected one row of 3 x #skin values per name");
    for (Eigen::Index i = 0; i < all.rows(); ++i)
      m.blendshapes.deltas.push_back(Eigen::Map<const RowMatX3d>(all.row(i).data(), ns, 3));
  }
  auto jaw = h5::read_matrix_d(f, "jaw/pivot_axis", file);
  if (jaw.rows() != 2 || jaw.cols() != 3) throw InputError(file, "jaw/pivot_axis", "expected 2 by 3");
  m.jaw_pivot = jaw.row(0).transpose();
  m.jaw_axis = jaw.row(1).transpose();
  return m;
}

}  // namespace softdeca::lhm
