// The .sdm model file: writer, validating reader, reference evaluation (see model_file.hpp).
#include "train/model_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "core/error.hpp"

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the .sdm writer copies native little-endian bytes");

namespace softdeca::train {
namespace {

constexpr char kMagic[8] = {'S', 'D', 'I', 'N', 'F', 'E', 'R', '\0'};
constexpr char kEnd[8] = {'S', 'D', 'E', 'N', 'D', '\0', '\0', '\0'};
constexpr std::uint32_t kVersion = 1;

/// A growing little-endian byte buffer.
struct Bytes {
  std::string data;
  template <class T> void put(T v) { data.append(reinterpret_cast<const char*>(&v), sizeof(T)); }
  template <class T> void put_array(const T* p, std::size_t n) {
    data.append(reinterpret_cast<const char*>(p), n * sizeof(T));
  }
};

/// Reads from a byte range; any overrun throws naming the section.
struct Reader {
  const char* p;
  const char* end;
  std::string file, section;
  void need(std::size_t n) const {
    if (static_cast<std::size_t>(end - p) < n)
      throw InputError(file, section, "payload shorter than its sizes say (expected a complete section)");
  }
  template <class T> T get() { need(sizeof(T)); T v; std::memcpy(&v, p, sizeof(T)); p += sizeof(T); return v; }
  template <class T> void get_array(T* out, std::size_t n) { need(n * sizeof(T)); std::memcpy(out, p, n * sizeof(T)); p += n * sizeof(T); }
};

void put_layers_shapes(Bytes& b, const std::vector<LayerShape>& L) {
  b.put<std::uint32_t>(L.size());
  for (const auto& l : L) { b.put(l.in); b.put(l.out); b.put(static_cast<std::uint32_t>(l.activation)); }
}

Activation checked_activation(std::uint32_t a, const std::string& file, const std::string& section) {
  if (a > 3) throw InputError(file, section, "activation " + std::to_string(a) + " (expected 0..3)");
  return static_cast<Activation>(a);
}

}  // namespace

Activation activation_from_name(const std::string& name) {
  if (name == "identity") return Activation::identity;
  if (name == "relu") return Activation::relu;
  if (name == "tanh") return Activation::tanh;
  if (name == "silu") return Activation::silu;
  throw std::invalid_argument("activation '" + name + "'");
}
const char* activation_name(Activation a) {
  switch (a) {
    case Activation::identity: return "identity";
    case Activation::relu: return "relu";
    case Activation::tanh: return "tanh";
    case Activation::silu: return "silu";
  }
  return "?";
}

std::size_t SdmModel::theta_size() const {
  std::size_t n = 0;
  for (const auto& l : main) n += std::size_t(l.out) * l.in + l.out;
  return n;
}

void SdmModel::validate(const std::string& where) const {
  auto fail = [&](const std::string& section, const std::string& what) {
    throw InputError(where, section, what);
  };
  const Eigen::Index n3 = 3 * Eigen::Index(num_vertices);
  if (num_vertices == 0 || faces.rows() == 0) fail("TOPO", "V and F must be > 0");
  if (faces.minCoeff() < 0 || faces.maxCoeff() >= int(num_vertices)) fail("TOPO", "face index out of range (expected < V)");
  if (rig_neutral.size() != n3 || rig_deltas.rows() != 52 || rig_deltas.cols() != n3) fail("RIG", "sizes (expected 3V and 52 by 3V)");
  if (idpca_mean.size() != n3 || idpca_basis.cols() != (idpca_basis.rows() ? n3 : idpca_basis.cols()) ||
      idpca_scale.size() != idpca_basis.rows())
    fail("IDPCA", "sizes (expected 3V, D_id by 3V, D_id)");
  if (matnorm_offset.size() != matnorm_scale.size()) fail("MATNORM", "offset and scale sizes differ");
  if (corr_mean.size() != n3 || (corr_basis.rows() && corr_basis.cols() != n3)) fail("CORR", "sizes (expected 3V, K by 3V)");
  if (hyper.empty() || main.empty()) fail("HYPER", "no layers (expected at least one in HYPER and MAIN)");
  Eigen::Index in = idpca_basis.rows() + matnorm_offset.size();
  for (std::size_t l = 0; l < hyper.size(); ++l) {
    if (hyper[l].W.cols() != in || hyper[l].b.size() != hyper[l].W.rows())
      fail("HYPER", "layer " + std::to_string(l) + " sizes (expected in = previous out)");
    in = hyper[l].W.rows();
    if (!hyper[l].W.allFinite() || !hyper[l].b.allFinite()) fail("HYPER", "layer " + std::to_string(l) + ": non-finite value");
  }
  if (std::size_t(in) != theta_size()) fail("HYPER", "last out differs from MAIN's theta size");
  std::uint32_t prev = 52;
  for (std::size_t l = 0; l < main.size(); ++l) {
    if (main[l].in != prev || main[l].out == 0) fail("MAIN", "layer " + std::to_string(l) + " sizes (expected in = previous out, first 52)");
    prev = main[l].out;
  }
  if (prev != corr_basis.rows()) fail("MAIN", "last out differs from K");
  if (!rig_neutral.allFinite() || !rig_deltas.allFinite()) fail("RIG", "non-finite value");
  if (!idpca_mean.allFinite() || !idpca_basis.allFinite() || !idpca_scale.allFinite() || (idpca_scale.array() <= 0).any())
    fail("IDPCA", "non-finite value or scale <= 0");
  if (!matnorm_offset.allFinite() || !matnorm_scale.allFinite() || (matnorm_scale.array() <= 0).any())
    fail("MATNORM", "non-finite value or scale <= 0");
  if (!corr_mean.allFinite() || !corr_basis.allFinite()) fail("CORR", "non-finite value");
}

void write_sdm(const std::string& path, const SdmModel& m) {
  m.validate(path);
  const std::uint32_t V = m.num_vertices;
  std::vector<std::pair<std::string, Bytes>> sections;
  auto section = [&](const char* tag) -> Bytes& { sections.emplace_back(tag, Bytes{}); return sections.back().second; };

  Bytes& meta = section("META    ");
  meta.put<std::uint64_t>(m.meta_json.size());
  meta.data += m.meta_json;

  Bytes& topo = section("TOPO    ");
  topo.put(V);
  topo.put<std::uint32_t>(m.faces.rows());
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f)
    for (int c = 0; c < 3; ++c) topo.put<std::uint32_t>(m.faces(f, c));

  Bytes& rig = section("RIG     ");
  rig.put_array(m.rig_neutral.data(), m.rig_neutral.size());
  rig.put_array(m.rig_deltas.data(), m.rig_deltas.size());

  Bytes& id = section("IDPCA   ");
  id.put<std::uint32_t>(m.idpca_basis.rows());
  id.put_array(m.idpca_mean.data(), m.idpca_mean.size());
  id.put_array(m.idpca_basis.data(), m.idpca_basis.size());
  id.put_array(m.idpca_scale.data(), m.idpca_scale.size());

  Bytes& mat = section("MATNORM ");
  mat.put<std::uint32_t>(m.matnorm_offset.size());
  mat.put_array(m.matnorm_offset.data(), m.matnorm_offset.size());
  mat.put_array(m.matnorm_scale.data(), m.matnorm_scale.size());

  Bytes& corr = section("CORR    ");
  corr.put<std::uint32_t>(m.corr_basis.rows());
  corr.put_array(m.corr_mean.data(), m.corr_mean.size());
  corr.put_array(m.corr_basis.data(), m.corr_basis.size());

  Bytes& hyper = section("HYPER   ");
  hyper.put<std::uint32_t>(m.hyper.size());
  for (const auto& l : m.hyper) {
    hyper.put<std::uint32_t>(l.W.cols());
    hyper.put<std::uint32_t>(l.W.rows());
    hyper.put(static_cast<std::uint32_t>(l.activation));
    hyper.put_array(l.W.data(), l.W.size());
    hyper.put_array(l.b.data(), l.b.size());
  }
  put_layers_shapes(section("MAIN    "), m.main);

  Bytes file;
  file.put_array(kMagic, 8);
  file.put(kVersion);
  file.put<std::uint32_t>(sections.size());
  for (const auto& [tag, b] : sections) {
    file.put_array(tag.data(), 8);
    file.put<std::uint64_t>(b.data.size());
    file.data += b.data;
  }
  file.put_array(kEnd, 8);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(file.data.data(), static_cast<std::streamsize>(file.data.size()));
    if (!out) throw std::runtime_error("cannot write " + tmp);
  }
  std::filesystem::rename(tmp, path);
}

SdmModel read_sdm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open (expected a .sdm model file)");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string bytes = ss.str();
  Reader head{bytes.data(), bytes.data() + bytes.size(), path, "header"};
  char magic[8];
  head.get_array(magic, 8);
  if (std::memcmp(magic, kMagic, 8) != 0) throw InputError(path, "magic", "expected SDINFER\\0 (not a model file)");
  const auto version = head.get<std::uint32_t>();
  if (version != kVersion) throw InputError(path, "format_version", std::to_string(version) + " (expected 1)");
  const auto count = head.get<std::uint32_t>();
  SdmModel m;
  std::vector<std::string> seen;
  for (std::uint32_t s = 0; s < count; ++s) {
    char tagc[8];
    head.get_array(tagc, 8);
    const std::string tag(tagc, 8);
    const auto size = head.get<std::uint64_t>();
    head.need(size);
    Reader r{head.p, head.p + size, path, "section " + tag};
    head.p += size;
    for (const auto& t : seen) if (t == tag) throw InputError(path, "section " + tag, "appears twice (expected once)");
    seen.push_back(tag);
    std::uint32_t V = m.num_vertices;
    auto need_topo = [&] { if (V == 0) throw InputError(path, "section " + tag, "before TOPO (expected TOPO first)"); };
    if (tag == "META    ") {
      const auto n = r.get<std::uint64_t>();
      r.need(n);
      m.meta_json.assign(r.p, n);
      r.p += n;
    } else if (tag == "TOPO    ") {
      V = m.num_vertices = r.get<std::uint32_t>();
      const auto F = r.get<std::uint32_t>();
      std::vector<std::uint32_t> idx(std::size_t(F) * 3);
      r.get_array(idx.data(), idx.size());
      m.faces.resize(F, 3);
      for (std::size_t k = 0; k < idx.size(); ++k) {
        if (idx[k] >= V) throw InputError(path, "section TOPO", "face index >= V");
        m.faces(k / 3, k % 3) = static_cast<int>(idx[k]);
      }
    } else if (tag == "RIG     ") {
      need_topo();
      m.rig_neutral.resize(3 * V);
      m.rig_deltas.resize(52, 3 * V);
      r.get_array(m.rig_neutral.data(), m.rig_neutral.size());
      r.get_array(m.rig_deltas.data(), m.rig_deltas.size());
    } else if (tag == "IDPCA   ") {
      need_topo();
      const auto D = r.get<std::uint32_t>();
      m.idpca_mean.resize(3 * V);
      m.idpca_basis.resize(D, 3 * V);
      m.idpca_scale.resize(D);
      r.get_array(m.idpca_mean.data(), m.idpca_mean.size());
      r.get_array(m.idpca_basis.data(), m.idpca_basis.size());
      r.get_array(m.idpca_scale.data(), m.idpca_scale.size());
    } else if (tag == "MATNORM ") {
      const auto D = r.get<std::uint32_t>();
      m.matnorm_offset.resize(D);
      m.matnorm_scale.resize(D);
      r.get_array(m.matnorm_offset.data(), D);
      r.get_array(m.matnorm_scale.data(), D);
    } else if (tag == "CORR    ") {
      need_topo();
      const auto K = r.get<std::uint32_t>();
      m.corr_mean.resize(3 * V);
      m.corr_basis.resize(K, 3 * V);
      r.get_array(m.corr_mean.data(), m.corr_mean.size());
      r.get_array(m.corr_basis.data(), m.corr_basis.size());
    } else if (tag == "HYPER   ") {
      const auto L = r.get<std::uint32_t>();
      for (std::uint32_t l = 0; l < L; ++l) {
        const auto i = r.get<std::uint32_t>(), o = r.get<std::uint32_t>();
        DenseLayer d;
        d.activation = checked_activation(r.get<std::uint32_t>(), path, "section HYPER");
        d.W.resize(o, i);
        d.b.resize(o);
        r.get_array(d.W.data(), d.W.size());
        r.get_array(d.b.data(), d.b.size());
        m.hyper.push_back(std::move(d));
      }
    } else if (tag == "MAIN    ") {
      const auto L = r.get<std::uint32_t>();
      for (std::uint32_t l = 0; l < L; ++l) {
        LayerShape s;
        s.in = r.get<std::uint32_t>();
        s.out = r.get<std::uint32_t>();
        s.activation = checked_activation(r.get<std::uint32_t>(), path, "section MAIN");
        m.main.push_back(s);
      }
    } else {
      continue;  // unknown section: skipped
    }
    if (r.p != r.end) throw InputError(path, "section " + tag, "payload longer than its sizes say");
  }
  for (const char* t : {"META    ", "TOPO    ", "RIG     ", "IDPCA   ", "MATNORM ", "CORR    ", "HYPER   ", "MAIN    "})
    if (std::find(seen.begin(), seen.end(), std::string(t, 8)) == seen.end())
      throw InputError(path, std::string("section ") + t, "missing (expected every required section once)");
  char end[8];
  head.section = "end marker";
  head.get_array(end, 8);
  if (std::memcmp(end, kEnd, 8) != 0) throw InputError(path, "end marker", "expected SDEND (truncated file?)");
  m.validate(path);
  return m;
}

Eigen::VectorXd activate(Activation a, Eigen::VectorXd x) {
  switch (a) {
    case Activation::identity: break;
    case Activation::relu: x = x.cwiseMax(0.0); break;
    case Activation::tanh: x = x.array().tanh(); break;
    case Activation::silu: x = x.array() / (1.0 + (-x.array()).exp()); break;
  }
  return x;
}

Eigen::VectorXd identity_code(const SdmModel& m, const Eigen::VectorXf& neutral) {
  const Eigen::VectorXd dx = neutral.cast<double>() - m.idpca_mean.cast<double>();
  Eigen::VectorXd z = m.idpca_basis.cast<double>() * dx;
  return z.cwiseQuotient(m.idpca_scale.cast<double>());
}

Eigen::VectorXd material_code(const SdmModel& m, const Eigen::VectorXd& params) {
  return (params - m.matnorm_offset).cwiseQuotient(m.matnorm_scale);
}

Eigen::VectorXd hyper_theta(const SdmModel& m, const Eigen::VectorXd& z) {
  Eigen::VectorXd x = z;
  for (const auto& l : m.hyper) x = activate(l.activation, l.W.cast<double>() * x + l.b.cast<double>());
  return x;
}

Eigen::VectorXd main_coefficients(const SdmModel& m, const Eigen::VectorXd& theta, const Eigen::VectorXd& w) {
  Eigen::VectorXd x = w;
  Eigen::Index at = 0;
  for (const auto& l : m.main) {
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> W(theta.data() + at, l.out, l.in);
    at += Eigen::Index(l.out) * l.in;
    const Eigen::Map<const Eigen::VectorXd> b(theta.data() + at, l.out);
    at += l.out;
    x = activate(l.activation, W * x + b);
  }
  return x;
}

Eigen::VectorXd correction(const SdmModel& m, const Eigen::VectorXd& c) {
  Eigen::VectorXd d = m.corr_mean.cast<double>();
  for (Eigen::Index k = 0; k < c.size(); ++k) d += c(k) * m.corr_basis.row(k).transpose().cast<double>();
  return d;
}

}  // namespace softdeca::train
