// Writer and validating reader of the .sdm model file and the .sdrig identity file
// (docs/inference-model-format.md). Little-endian on disk whatever the host.
#include "softdeca/infer/model_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "json.hpp"
#include "softdeca/infer/rig.hpp"

namespace softdeca::infer {

namespace {

constexpr char kModelMagic[8] = {'S', 'D', 'I', 'N', 'F', 'E', 'R', '\0'};
constexpr char kEndMarker[8] = {'S', 'D', 'E', 'N', 'D', '\0', '\0', '\0'};
constexpr char kRigMagic[8] = {'S', 'D', 'R', 'I', 'G', '\0', '\0', '\0'};
const char* const kRequiredTags[] = {"META", "TOPO", "RIG", "IDPCA", "MATNORM", "CORR", "HYPER", "MAIN"};

// ---------------------------------------------------------------------------------------------
// Byte encoding: little-endian; on a little-endian host arrays are copied as they are.

bool host_is_little_endian() {
  const std::uint32_t one = 1;
  unsigned char first;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

class Writer {
 public:
  void bytes(const char* p, std::size_t n) { out_.append(p, n); }
  void u32(std::uint32_t x) { for (int k = 0; k < 4; ++k) out_ += char((x >> (8 * k)) & 0xFF); }
  void u64(std::uint64_t x) { for (int k = 0; k < 8; ++k) out_ += char((x >> (8 * k)) & 0xFF); }
  void f32(const float* p, std::size_t n) {
    if (host_is_little_endian()) return bytes(reinterpret_cast<const char*>(p), 4 * n);
    for (std::size_t i = 0; i < n; ++i) { std::uint32_t u; std::memcpy(&u, p + i, 4); u32(u); }
  }
  void f64(const double* p, std::size_t n) {
    if (host_is_little_endian()) return bytes(reinterpret_cast<const char*>(p), 8 * n);
    for (std::size_t i = 0; i < n; ++i) { std::uint64_t u; std::memcpy(&u, p + i, 8); u64(u); }
  }
  std::size_t size() const { return out_.size(); }
  std::string& str() { return out_; }

 private:
  std::string out_;
};

/// Cursor over one section's payload; every read is bounds-checked and names the field.
class Reader {
 public:
  Reader(const std::string& file, std::string section, const char* data, std::size_t size)
      : file_(file), section_(std::move(section)), p_(data), n_(size) {}

  [[noreturn]] void fail(const std::string& field, const std::string& problem) const {
    throw Error(file_, section_, field, problem);
  }
  std::size_t left() const { return n_ - i_; }
  void need(std::uint64_t bytes, const std::string& field) const {
    if (bytes > left())
      fail(field, "payload too short: needs " + std::to_string(bytes) + " more bytes, has " +
                      std::to_string(left()) + " (section size mismatch or truncated file)");
  }
  std::uint32_t u32(const std::string& field) {
    need(4, field);
    std::uint32_t x = 0;
    for (int k = 0; k < 4; ++k) x |= std::uint32_t(static_cast<unsigned char>(p_[i_ + k])) << (8 * k);
    i_ += 4;
    return x;
  }
  std::uint64_t u64(const std::string& field) {
    need(8, field);
    std::uint64_t x = 0;
    for (int k = 0; k < 8; ++k) x |= std::uint64_t(static_cast<unsigned char>(p_[i_ + k])) << (8 * k);
    i_ += 8;
    return x;
  }
  void f32(float* out, std::uint64_t n, const std::string& field) {
    need(n * 4, field);
    if (host_is_little_endian()) {
      std::memcpy(out, p_ + i_, std::size_t(4 * n));
      i_ += std::size_t(4 * n);
      return;
    }
    for (std::uint64_t k = 0; k < n; ++k) {
      const std::uint32_t u = u32(field);
      std::memcpy(out + k, &u, 4);
    }
  }
  void f64(double* out, std::uint64_t n, const std::string& field) {
    need(n * 8, field);
    if (host_is_little_endian()) {
      std::memcpy(out, p_ + i_, std::size_t(8 * n));
      i_ += std::size_t(8 * n);
      return;
    }
    for (std::uint64_t k = 0; k < n; ++k) {
      const std::uint64_t u = u64(field);
      std::memcpy(out + k, &u, 8);
    }
  }
  std::string text(std::uint64_t n, const std::string& field) {
    need(n, field);
    std::string s(p_ + i_, p_ + i_ + n);
    i_ += n;
    return s;
  }
  void vector(Eigen::VectorXf& v, std::uint64_t n, const std::string& field) {
    need(n * 4, field);
    v.resize(Eigen::Index(n));
    f32(v.data(), n, field);
  }
  void matrix(MatrixXfR& m, std::uint64_t rows, std::uint64_t cols, const std::string& field) {
    if (rows != 0 && cols > left() / 4 / rows)  // rows * cols * 4 > left(), without overflow
      fail(field, "payload too short for " + std::to_string(rows) + " by " + std::to_string(cols) +
                      " floats: has " + std::to_string(left()) + " bytes (section size mismatch or truncated file)");
    m.resize(Eigen::Index(rows), Eigen::Index(cols));
    f32(m.data(), rows * cols, field);
  }
  /// The payload must be used up exactly.
  void finish() const {
    if (left() != 0)
      fail("payload_bytes", std::to_string(left()) + " bytes left after the last field "
                            "(section size mismatch: expected the payload to end there)");
  }

 private:
  const std::string& file_;
  std::string section_;
  const char* p_;
  std::size_t n_, i_ = 0;
};

std::string read_whole_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw Error(path, "", "", "cannot open the file for reading");
  const std::streamoff size = in.tellg();
  if (size < 0) throw Error(path, "", "", "cannot read the file's size");
  std::string bytes(std::size_t(size), '\0');
  in.seekg(0);
  if (!in.read(bytes.data(), size)) throw Error(path, "", "", "read failed");
  return bytes;
}

void write_whole_file(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(path, "", "", "cannot open " + tmp + " for writing");
    out.write(bytes.data(), std::streamsize(bytes.size()));
    out.flush();
    if (!out) { std::remove(tmp.c_str()); throw Error(path, "", "", "write failed (disk full?)"); }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw Error(path, "", "", "cannot rename " + tmp + " onto the file");
  }
}

std::string tag_name(const char* tag8) {
  std::string s(tag8, 8);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  return s;
}

std::string printable(const char* p, std::size_t n) {
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(p[i]);
    if (c >= 32 && c < 127) s += char(c);
    else { char buf[8]; std::snprintf(buf, sizeof buf, "\\x%02x", c); s += buf; }
  }
  return s;
}

// ---------------------------------------------------------------------------------------------
// Validation helpers

std::string shape_of(Eigen::Index r, Eigen::Index c) {
  return std::to_string(r) + " by " + std::to_string(c);
}

void check_finite(const float* p, std::size_t n, const std::string& where, const char* section,
                  const std::string& field) {
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(p[i]))
      throw Error(where, section, field + "[" + std::to_string(i) + "]",
                  "value " + std::to_string(p[i]) + " (expected a finite number)");
}
void check_finite(const double* p, std::size_t n, const std::string& where, const char* section,
                  const std::string& field) {
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(p[i]))
      throw Error(where, section, field + "[" + std::to_string(i) + "]",
                  "value " + std::to_string(p[i]) + " (expected a finite number)");
}
void check_size(Eigen::Index got, std::uint64_t expected, const std::string& where,
                const char* section, const std::string& field, const std::string& what) {
  if (std::uint64_t(got) != expected)
    throw Error(where, section, field, "size " + std::to_string(got) + " (expected " + what + " = " +
                                           std::to_string(expected) + ")");
}
void check_names(const std::vector<std::string>& names, const std::string& where,
                 const std::string& field, bool normalise) {
  std::set<std::string> seen;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i].empty())
      throw Error(where, "META", field + "[" + std::to_string(i) + "]", "empty name (expected a name)");
    const std::string key = normalise ? normalise_shape_name(names[i]) : names[i];
    if (!seen.insert(key).second)
      throw Error(where, "META", field + "[" + std::to_string(i) + "]",
                  "'" + names[i] + "' repeats an earlier name (expected distinct names)");
  }
}

Activation activation_from(std::uint32_t code, const Reader& r, const std::string& field) {
  if (code > 3)
    r.fail(field, "activation code " + std::to_string(code) +
                      " (expected 0 identity, 1 relu, 2 tanh or 3 silu)");
  return static_cast<Activation>(code);
}

// ---------------------------------------------------------------------------------------------
// META JSON

std::string meta_json(const ModelFile& m) {
  auto names = [](const std::vector<std::string>& v) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + detail::json_quote(v[i]);
    return s + "]";
  };
  return "{\"blendshape_names\":" + names(m.blendshape_names) + ",\"units\":" +
         detail::json_quote(m.units) + ",\"material_names\":" + names(m.material_names) +
         ",\"training\":" + (m.training_json.empty() ? std::string("{}") : m.training_json) +
         ",\"created_by\":" + detail::json_quote(m.created_by) + "}";
}

std::vector<std::string> string_array(const detail::Json* v, const std::string& where,
                                      const std::string& field) {
  if (!v || v->type != detail::Json::Type::array)
    throw Error(where, "META", field, "missing or not an array (expected an array of strings)");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < v->array.size(); ++i) {
    if (v->array[i].type != detail::Json::Type::string)
      throw Error(where, "META", field + "[" + std::to_string(i) + "]", "not a string (expected a name)");
    out.push_back(v->array[i].string);
  }
  return out;
}

void parse_meta(const std::string& text, ModelFile& m, const std::string& where) {
  detail::Json j;
  try {
    j = detail::parse_json(text);
  } catch (const std::runtime_error& e) {
    throw Error(where, "META", "json", std::string("malformed JSON: ") + e.what());
  }
  if (j.type != detail::Json::Type::object)
    throw Error(where, "META", "json", "not a JSON object (expected {\"blendshape_names\": ...})");
  m.blendshape_names = string_array(j.find("blendshape_names"), where, "blendshape_names");
  m.material_names = string_array(j.find("material_names"), where, "material_names");
  const detail::Json* units = j.find("units");
  if (!units || units->type != detail::Json::Type::string)
    throw Error(where, "META", "units", "missing or not a string (expected \"mm\")");
  m.units = units->string;
  const detail::Json* created = j.find("created_by");
  m.created_by = (created && created->type == detail::Json::Type::string) ? created->string : "";
  const detail::Json* training = j.find("training");
  m.training_json = training ? text.substr(training->begin, training->end - training->begin) : "{}";
}

}  // namespace

// =============================================================================================
// ModelFile

std::size_t ModelFile::theta_size() const {
  std::size_t n = 0;
  for (const auto& l : main) n += std::size_t(l.out) * l.in + l.out;
  return n;
}

void ModelFile::validate(const std::string& where) const {
  // META
  check_size(Eigen::Index(blendshape_names.size()), kNumShapes, where, "META", "blendshape_names",
             "the 52 ARKit shapes");
  check_names(blendshape_names, where, "blendshape_names", true);
  check_size(Eigen::Index(material_names.size()), d_mat(), where, "META", "material_names",
             "MATNORM D_mat");
  check_names(material_names, where, "material_names", false);
  if (units != "mm") throw Error(where, "META", "units", "'" + units + "' (expected \"mm\")");
  try {
    if (detail::parse_json(training_json.empty() ? "{}" : training_json).type != detail::Json::Type::object)
      throw std::runtime_error("offset 0: expected a JSON object");
  } catch (const std::runtime_error& e) {
    throw Error(where, "META", "training", std::string("not a JSON object: ") + e.what());
  }
  // TOPO
  const std::uint64_t V = num_vertices, n3 = 3ull * V;
  if (V == 0) throw Error(where, "TOPO", "V", "0 vertices (expected at least 1)");
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (faces(f, c) >= V)
        throw Error(where, "TOPO", "faces[" + std::to_string(f) + "][" + std::to_string(c) + "]",
                    "index " + std::to_string(faces(f, c)) + " (expected < V = " + std::to_string(V) + ")");
  // RIG
  check_size(rig_neutral.size(), n3, where, "RIG", "neutral", "3V");
  check_size(rig_deltas.rows(), kNumShapes, where, "RIG", "deltas rows", "52 shapes");
  check_size(rig_deltas.cols(), n3, where, "RIG", "deltas columns", "3V");
  check_finite(rig_neutral.data(), std::size_t(rig_neutral.size()), where, "RIG", "neutral");
  check_finite(rig_deltas.data(), std::size_t(rig_deltas.size()), where, "RIG", "deltas");
  // IDPCA
  check_size(idpca_mean.size(), n3, where, "IDPCA", "mean", "3V");
  check_size(idpca_basis.cols(), n3, where, "IDPCA", "basis columns", "3V");
  check_size(idpca_scale.size(), d_id(), where, "IDPCA", "scales", "D_id");
  check_finite(idpca_mean.data(), std::size_t(idpca_mean.size()), where, "IDPCA", "mean");
  check_finite(idpca_basis.data(), std::size_t(idpca_basis.size()), where, "IDPCA", "basis");
  check_finite(idpca_scale.data(), std::size_t(idpca_scale.size()), where, "IDPCA", "scales");
  for (Eigen::Index k = 0; k < idpca_scale.size(); ++k)
    if (idpca_scale[k] == 0.0f)
      throw Error(where, "IDPCA", "scales[" + std::to_string(k) + "]", "0 (expected non-zero)");
  // MATNORM
  check_size(matnorm_scale.size(), d_mat(), where, "MATNORM", "scale", "D_mat");
  check_finite(matnorm_offset.data(), std::size_t(matnorm_offset.size()), where, "MATNORM", "offset");
  check_finite(matnorm_scale.data(), std::size_t(matnorm_scale.size()), where, "MATNORM", "scale");
  for (Eigen::Index j = 0; j < matnorm_scale.size(); ++j)
    if (matnorm_scale[j] == 0.0)
      throw Error(where, "MATNORM", "scale[" + std::to_string(j) + "]", "0 (expected non-zero)");
  // CORR
  if (k() == 0) throw Error(where, "CORR", "K", "0 basis vectors (expected at least 1)");
  check_size(corr_mean.size(), n3, where, "CORR", "mean", "3V");
  check_size(corr_basis.cols(), n3, where, "CORR", "basis columns", "3V");
  check_finite(corr_mean.data(), std::size_t(corr_mean.size()), where, "CORR", "mean");
  check_finite(corr_basis.data(), std::size_t(corr_basis.size()), where, "CORR", "basis");
  if (corr_bfloat16) {  // bfloat16 basis: every value's lower 16 bits zero
    if (corr_scale.size() > 0)
      throw Error(where, "CORR", "scales", "given with a bfloat16 basis (expected int16 scales or bfloat16, not both)");
    for (Eigen::Index r = 0; r < corr_basis.rows(); ++r)
      for (Eigen::Index i = 0; i < corr_basis.cols(); ++i) {
        std::uint32_t u;
        std::memcpy(&u, &corr_basis(r, i), 4);
        if (u & 0xFFFFu)
          throw Error(where, "CORR", "basis[" + std::to_string(r) + "][" + std::to_string(i) + "]",
                      "not a bfloat16 value (expected the lower 16 bits of the float32 zero)");
      }
  }
  if (corr_scale.size() > 0) {  // int16 basis: every value on its row's grid
    check_size(corr_scale.size(), k(), where, "CORR", "scales", "K");
    check_finite(corr_scale.data(), std::size_t(corr_scale.size()), where, "CORR", "scales");
    for (Eigen::Index r = 0; r < corr_scale.size(); ++r) {
      if (!(corr_scale[r] > 0.0f))
        throw Error(where, "CORR", "scales[" + std::to_string(r) + "]", "not positive (expected > 0)");
      for (Eigen::Index i = 0; i < corr_basis.cols(); ++i) {
        const float q = std::nearbyint(corr_basis(r, i) / corr_scale[r]);
        if (std::abs(q) > 32767.0f || q * corr_scale[r] != corr_basis(r, i))
          throw Error(where, "CORR", "basis[" + std::to_string(r) + "][" + std::to_string(i) + "]",
                      "not on its int16 grid (expected float(q) * scales[k], |q| <= 32767)");
      }
    }
  }
  // MAIN
  if (main.empty()) throw Error(where, "MAIN", "L", "0 layers (expected at least 1)");
  for (std::size_t l = 0; l < main.size(); ++l) {
    const std::string f = "layer " + std::to_string(l);
    const std::uint32_t expected_in = l == 0 ? kNumShapes : main[l - 1].out;
    if (main[l].in != expected_in)
      throw Error(where, "MAIN", f + " in", std::to_string(main[l].in) + " (expected " +
                                                (l == 0 ? "S = 52" : "the previous layer's out = " + std::to_string(expected_in)) + ")");
    if (main[l].out == 0) throw Error(where, "MAIN", f + " out", "0 (expected at least 1)");
    if (std::uint32_t(main[l].activation) > 3)
      throw Error(where, "MAIN", f + " activation", "code > 3 (expected 0..3)");
  }
  if (main.back().out != k())
    throw Error(where, "MAIN", "last layer out", std::to_string(main.back().out) +
                                                    " (expected CORR K = " + std::to_string(k()) + ")");
  // HYPER
  if (hyper.empty()) throw Error(where, "HYPER", "L", "0 layers (expected at least 1)");
  for (std::size_t l = 0; l < hyper.size(); ++l) {
    const std::string f = "layer " + std::to_string(l);
    const auto& h = hyper[l];
    const std::uint64_t expected_in = l == 0 ? std::uint64_t(d_id()) + d_mat() : hyper[l - 1].W.rows();
    if (std::uint64_t(h.W.cols()) != expected_in)
      throw Error(where, "HYPER", f + " in", std::to_string(h.W.cols()) + " (expected " +
                                                 (l == 0 ? "D_id + D_mat = " : "the previous layer's out = ") +
                                                 std::to_string(expected_in) + ")");
    if (h.W.rows() == 0) throw Error(where, "HYPER", f + " out", "0 (expected at least 1)");
    check_size(h.b.size(), std::uint64_t(h.W.rows()), where, "HYPER", f + " b", "out");
    if (std::uint32_t(h.activation) > 3)
      throw Error(where, "HYPER", f + " activation", "code > 3 (expected 0..3)");
    check_finite(h.W.data(), std::size_t(h.W.size()), where, "HYPER", f + " W");
    check_finite(h.b.data(), std::size_t(h.b.size()), where, "HYPER", f + " b");
  }
  if (std::uint64_t(hyper.back().W.rows()) != theta_size())
    throw Error(where, "HYPER", "last layer out", std::to_string(hyper.back().W.rows()) +
                                                     " (expected the size of theta that MAIN needs = " +
                                                     std::to_string(theta_size()) + ")");
}

void ModelFile::write(const std::string& path) const {
  validate(path);
  Writer w;
  w.bytes(kModelMagic, 8);
  const bool int16_basis = corr_scale.size() > 0;
  w.u32(corr_bfloat16 ? 3 : int16_basis ? 2 : 1);  // the oldest version that holds the model
  w.u32(8);
  auto section = [&w](const char* name, const auto& fill) {
    char tag[8];
    std::memset(tag, ' ', 8);
    std::memcpy(tag, name, std::strlen(name));
    w.bytes(tag, 8);
    const std::size_t size_at = w.size();
    w.u64(0);
    const std::size_t start = w.size();
    fill();
    const std::uint64_t n = w.size() - start;
    for (int k = 0; k < 8; ++k) w.str()[size_at + k] = char((n >> (8 * k)) & 0xFF);
  };
  const std::uint32_t V = num_vertices;
  section("META", [&] {
    const std::string json = meta_json(*this);
    w.u64(json.size());
    w.bytes(json.data(), json.size());
  });
  section("TOPO", [&] {
    w.u32(V);
    w.u32(std::uint32_t(faces.rows()));
    for (Eigen::Index i = 0; i < faces.size(); ++i) w.u32(faces.data()[i]);
  });
  section("RIG", [&] {
    w.f32(rig_neutral.data(), std::size_t(rig_neutral.size()));
    w.f32(rig_deltas.data(), std::size_t(rig_deltas.size()));
  });
  section("IDPCA", [&] {
    w.u32(d_id());
    w.f32(idpca_mean.data(), std::size_t(idpca_mean.size()));
    w.f32(idpca_basis.data(), std::size_t(idpca_basis.size()));
    w.f32(idpca_scale.data(), std::size_t(idpca_scale.size()));
  });
  section("MATNORM", [&] {
    w.u32(d_mat());
    w.f64(matnorm_offset.data(), std::size_t(matnorm_offset.size()));
    w.f64(matnorm_scale.data(), std::size_t(matnorm_scale.size()));
  });
  section("CORR", [&] {
    w.u32(k());
    if (int16_basis || corr_bfloat16) w.u32(int16_basis ? 1 : 2);  // versions 2 and 3: the encoding
    w.f32(corr_mean.data(), std::size_t(corr_mean.size()));
    if (corr_bfloat16) {  // the upper halves of the float32 values
      for (Eigen::Index i = 0; i < corr_basis.size(); ++i) {
        std::uint32_t u;
        std::memcpy(&u, corr_basis.data() + i, 4);
        w.str() += char((u >> 16) & 0xFF);
        w.str() += char(u >> 24);
      }
      return;
    }
    if (!int16_basis) {
      w.f32(corr_basis.data(), std::size_t(corr_basis.size()));
      return;
    }
    w.f32(corr_scale.data(), std::size_t(corr_scale.size()));
    for (Eigen::Index r = 0; r < corr_basis.rows(); ++r)
      for (Eigen::Index i = 0; i < corr_basis.cols(); ++i) {
        const auto q = static_cast<std::int16_t>(std::nearbyint(corr_basis(r, i) / corr_scale[r]));
        const auto u = static_cast<std::uint16_t>(q);
        w.str() += char(u & 0xFF);
        w.str() += char(u >> 8);
      }
  });
  section("HYPER", [&] {
    w.u32(std::uint32_t(hyper.size()));
    for (const auto& l : hyper) {
      w.u32(std::uint32_t(l.W.cols()));
      w.u32(std::uint32_t(l.W.rows()));
      w.u32(std::uint32_t(l.activation));
      w.f32(l.W.data(), std::size_t(l.W.size()));
      w.f32(l.b.data(), std::size_t(l.b.size()));
    }
  });
  section("MAIN", [&] {
    w.u32(std::uint32_t(main.size()));
    for (const auto& l : main) {
      w.u32(l.in);
      w.u32(l.out);
      w.u32(std::uint32_t(l.activation));
    }
  });
  w.bytes(kEndMarker, 8);
  write_whole_file(path, w.str());
}

Eigen::VectorXf quantize_basis_i16(MatrixXfR& basis) {
  Eigen::VectorXf scale(basis.rows());
  for (Eigen::Index r = 0; r < basis.rows(); ++r) {
    const float top = basis.row(r).cwiseAbs().maxCoeff();
    scale[r] = top > 0.0f ? top / 32767.0f : 1.0f;
    for (Eigen::Index i = 0; i < basis.cols(); ++i) {
      const float q = std::min(32767.0f, std::max(-32767.0f, std::nearbyint(basis(r, i) / scale[r])));
      basis(r, i) = q * scale[r];
    }
  }
  return scale;
}

// bfloat16 rounding: u + 0x7FFF + (bit 16 of u), then the lower 16 bits cleared (ties to even).
float quantize_basis_bf16(MatrixXfR& basis) {
  float change = 0.0f;
  for (Eigen::Index i = 0; i < basis.size(); ++i) {
    float& b = basis.data()[i];
    std::uint32_t u;
    std::memcpy(&u, &b, 4);
    u = (u + 0x7FFFu + ((u >> 16) & 1u)) & 0xFFFF0000u;
    float rounded;
    std::memcpy(&rounded, &u, 4);
    change = std::max(change, std::abs(rounded - b));
    b = rounded;
  }
  return change;
}

ModelFile ModelFile::read(const std::string& path) {
  const std::string bytes = read_whole_file(path);
  Reader header(path, "header", bytes.data(), bytes.size());
  header.need(16, "magic");
  if (std::memcmp(bytes.data(), kModelMagic, 8) != 0)
    header.fail("magic", "\"" + printable(bytes.data(), 8) +
                             "\" (expected \"SDINFER\\0\": not a softdeca inference model)");
  header.text(8, "magic");
  const std::uint32_t version = header.u32("format_version");
  if (version < 1 || version > 3)
    header.fail("format_version", std::to_string(version) + " (this library reads versions 1 to 3)");
  const std::uint32_t count = header.u32("section_count");

  // Section table: tag -> payload span. Unknown tags are skipped; a known one twice is an error.
  std::map<std::string, std::pair<const char*, std::size_t>> payloads;
  std::size_t at = 16;
  for (std::uint32_t s = 0; s < count; ++s) {
    Reader table(path, "header", bytes.data() + at, bytes.size() - at);
    const std::string field = "section " + std::to_string(s) + " of " + std::to_string(count);
    table.need(16, field + " tag and payload_bytes (file truncated)");
    const std::string tag = tag_name(bytes.data() + at);
    table.text(8, field);
    const std::uint64_t n = table.u64(field);
    Reader body(path, tag, bytes.data() + at + 16, bytes.size() - at - 16);
    body.need(n, "payload_bytes (file truncated)");
    for (const char* t : kRequiredTags)
      if (tag == t && !payloads.emplace(tag, std::make_pair(bytes.data() + at + 16, std::size_t(n))).second)
        body.fail("tag", "appears twice (expected every section once)");
    at += 16 + std::size_t(n);
  }
  if (bytes.size() - at < 8 || std::memcmp(bytes.data() + at, kEndMarker, 8) != 0)
    header.fail("end marker", "missing after the last section (file truncated or section_count wrong)");
  if (bytes.size() - at != 8)
    header.fail("end marker", std::to_string(bytes.size() - at - 8) + " bytes after it (expected none)");
  for (const char* t : kRequiredTags)
    if (!payloads.count(t)) throw Error(path, t, "", "missing (expected every required section once)");
  auto reader = [&](const char* tag) {
    const auto& [p, n] = payloads.at(tag);
    return Reader(path, tag, p, n);
  };

  ModelFile m;
  {
    Reader r = reader("META");
    const std::uint64_t n = r.u64("n");
    parse_meta(r.text(n, "json"), m, path);
    r.finish();
  }
  std::uint64_t V = 0;
  {
    Reader r = reader("TOPO");
    m.num_vertices = r.u32("V");
    V = m.num_vertices;
    const std::uint32_t F = r.u32("F");
    r.need(std::uint64_t(F) * 12, "faces");
    m.faces.resize(F, 3);
    for (Eigen::Index i = 0; i < m.faces.size(); ++i) m.faces.data()[i] = r.u32("faces");
    r.finish();
  }
  const std::uint64_t n3 = 3 * V;
  {
    Reader r = reader("RIG");
    r.vector(m.rig_neutral, n3, "neutral");
    r.matrix(m.rig_deltas, kNumShapes, n3, "deltas");
    r.finish();
  }
  {
    Reader r = reader("IDPCA");
    const std::uint32_t d = r.u32("D_id");
    r.vector(m.idpca_mean, n3, "mean");
    r.matrix(m.idpca_basis, d, n3, "basis");
    r.vector(m.idpca_scale, d, "scales");
    r.finish();
  }
  {
    Reader r = reader("MATNORM");
    const std::uint32_t d = r.u32("D_mat");
    r.need(std::uint64_t(d) * 16, "offset and scale");
    m.matnorm_offset.resize(d);
    m.matnorm_scale.resize(d);
    r.f64(m.matnorm_offset.data(), d, "offset");
    r.f64(m.matnorm_scale.data(), d, "scale");
    r.finish();
  }
  {
    Reader r = reader("CORR");
    const std::uint32_t K = r.u32("K");
    const std::uint32_t encoding = version >= 2 ? r.u32("encoding") : 0;
    const std::uint32_t max_encoding = version >= 3 ? 2 : 1;
    if (encoding > max_encoding)
      r.fail("encoding", std::to_string(encoding) + (version >= 3 ? " (expected 0 float32, 1 int16 or 2 bfloat16)"
                                                                : " (expected 0 float32 or 1 int16 in format version 2)"));
    r.vector(m.corr_mean, n3, "mean");
    if (encoding == 0) {
      r.matrix(m.corr_basis, K, n3, "basis");
    } else if (encoding == 2) {
      m.corr_bfloat16 = true;
      r.need(std::uint64_t(K) * n3 * 2, "basis");
      m.corr_basis.resize(K, Eigen::Index(n3));
      const std::string raw = r.text(std::uint64_t(K) * n3 * 2, "basis");
      for (Eigen::Index i = 0; i < m.corr_basis.size(); ++i) {
        const std::uint32_t u = (std::uint32_t(std::uint8_t(raw[2 * i])) << 16) |
                                (std::uint32_t(std::uint8_t(raw[2 * i + 1])) << 24);
        std::memcpy(m.corr_basis.data() + i, &u, 4);
      }
    } else {
      r.vector(m.corr_scale, K, "scales");
      r.need(std::uint64_t(K) * n3 * 2, "basis");
      m.corr_basis.resize(K, Eigen::Index(n3));
      const std::string raw = r.text(std::uint64_t(K) * n3 * 2, "basis");
      for (Eigen::Index r2 = 0; r2 < m.corr_basis.rows(); ++r2)
        for (Eigen::Index i = 0; i < m.corr_basis.cols(); ++i) {
          const std::size_t at = 2 * std::size_t(r2 * m.corr_basis.cols() + i);
          const auto u = std::uint16_t(std::uint8_t(raw[at]) | (std::uint16_t(std::uint8_t(raw[at + 1])) << 8));
          m.corr_basis(r2, i) = float(static_cast<std::int16_t>(u)) * m.corr_scale[r2];
        }
    }
    r.finish();
  }
  {
    Reader r = reader("HYPER");
    const std::uint32_t L = r.u32("L");
    for (std::uint32_t l = 0; l < L; ++l) {
      const std::string f = "layer " + std::to_string(l);
      const std::uint32_t in = r.u32(f + " in"), out = r.u32(f + " out");
      DenseLayer layer;
      layer.activation = activation_from(r.u32(f + " activation"), r, f + " activation");
      r.matrix(layer.W, out, in, f + " W");
      r.vector(layer.b, out, f + " b");
      m.hyper.push_back(std::move(layer));
    }
    r.finish();
  }
  {
    Reader r = reader("MAIN");
    const std::uint32_t L = r.u32("L");
    r.need(std::uint64_t(L) * 12, "layers");
    for (std::uint32_t l = 0; l < L; ++l) {
      const std::string f = "layer " + std::to_string(l);
      LayerShape s;
      s.in = r.u32(f + " in");
      s.out = r.u32(f + " out");
      s.activation = activation_from(r.u32(f + " activation"), r, f + " activation");
      m.main.push_back(s);
    }
    r.finish();
  }
  m.validate(path);
  return m;
}

// =============================================================================================
// IdentityFile

void IdentityFile::validate(const std::string& where) const {
  if (neutral.size() == 0 || neutral.size() % 3 != 0)
    throw Error(where, "", "neutral", "size " + std::to_string(neutral.size()) +
                                          " (expected 3V floats, V >= 1)");
  check_size(deltas.rows(), kNumShapes, where, "", "deltas rows", "52 shapes");
  check_size(deltas.cols(), std::uint64_t(neutral.size()), where, "", "deltas columns", "3V");
  check_finite(neutral.data(), std::size_t(neutral.size()), where, "", "neutral");
  check_finite(deltas.data(), std::size_t(deltas.size()), where, "", "deltas");
}

void IdentityFile::write(const std::string& path) const {
  validate(path);
  Writer w;
  w.bytes(kRigMagic, 8);
  w.u32(kIdentityFormatVersion);
  w.u32(std::uint32_t(neutral.size() / 3));
  w.u32(kNumShapes);
  w.f32(neutral.data(), std::size_t(neutral.size()));
  w.f32(deltas.data(), std::size_t(deltas.size()));
  const std::string json = "{\"name\":" + detail::json_quote(name) + "}";
  w.u64(json.size());
  w.bytes(json.data(), json.size());
  write_whole_file(path, w.str());
}

IdentityFile IdentityFile::read(const std::string& path) {
  const std::string bytes = read_whole_file(path);
  Reader r(path, "", bytes.data(), bytes.size());
  r.need(8, "magic");
  if (std::memcmp(bytes.data(), kRigMagic, 8) != 0)
    r.fail("magic", "\"" + printable(bytes.data(), 8) + "\" (expected \"SDRIG\\0\\0\\0\": not a softdeca identity file)");
  r.text(8, "magic");
  const std::uint32_t version = r.u32("format_version");
  if (version != kIdentityFormatVersion)
    r.fail("format_version", std::to_string(version) + " (this library reads version 1 only)");
  const std::uint32_t V = r.u32("V");
  if (V == 0) r.fail("V", "0 (expected at least 1 vertex)");
  const std::uint32_t S = r.u32("S");
  if (S != kNumShapes) r.fail("S", std::to_string(S) + " (expected 52)");
  IdentityFile id;
  r.vector(id.neutral, 3ull * V, "neutral (file truncated?)");
  r.matrix(id.deltas, S, 3ull * V, "deltas (file truncated?)");
  const std::uint64_t n = r.u64("meta n (file truncated?)");
  const std::string json = r.text(n, "meta (file truncated?)");
  r.finish();
  try {
    const detail::Json j = detail::parse_json(json);
    const detail::Json* name = j.find("name");
    if (j.type != detail::Json::Type::object || !name || name->type != detail::Json::Type::string)
      throw std::runtime_error("offset 0: expected {\"name\": \"...\"}");
    id.name = name->string;
  } catch (const std::runtime_error& e) {
    throw Error(path, "", "meta", std::string("malformed: ") + e.what());
  }
  id.validate(path);
  return id;
}

}  // namespace softdeca::infer
