// The .sdm model file through the inference library (softdeca::infer::ModelFile), and the
// descriptor / correction formulas the trainer shares with it (see model_file.hpp).
#include "train/model_file.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "core/error.hpp"
#include "core/summary.hpp"
#include "softdeca/infer/model_file.hpp"

namespace softdeca::train {
namespace inf = softdeca::infer;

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

namespace {

/// The library's ModelFile from ours (META's JSON split into its fields).
inf::ModelFile to_library(const SdmModel& m) {
  inf::ModelFile f;
  const Json meta = Json::parse(m.meta_json);
  f.blendshape_names = meta.at("blendshape_names").get<std::vector<std::string>>();
  f.material_names = meta.at("material_names").get<std::vector<std::string>>();
  f.units = meta.value("units", "mm");
  f.created_by = meta.value("created_by", "softdeca train");
  f.training_json = meta.contains("training") ? meta["training"].dump() : "{}";
  f.num_vertices = m.num_vertices;
  f.faces = m.faces.cast<std::uint32_t>();
  f.rig_neutral = m.rig_neutral;
  f.rig_deltas = m.rig_deltas;
  f.idpca_mean = m.idpca_mean;
  f.idpca_basis = m.idpca_basis;
  f.idpca_scale = m.idpca_scale;
  f.matnorm_offset = m.matnorm_offset;
  f.matnorm_scale = m.matnorm_scale;
  f.corr_mean = m.corr_mean;
  f.corr_basis = m.corr_basis;
  f.corr_scale = m.corr_scale;
  f.corr_bfloat16 = m.corr_bfloat16;
  for (const auto& l : m.hyper) f.hyper.push_back({l.activation, l.W, l.b});
  f.main = m.main;
  return f;
}

SdmModel from_library(const inf::ModelFile& f) {
  SdmModel m;
  Json meta = {{"blendshape_names", f.blendshape_names}, {"units", f.units}, {"material_names", f.material_names},
               {"training", Json::parse(f.training_json.empty() ? "{}" : f.training_json)}, {"created_by", f.created_by}};
  m.meta_json = meta.dump();
  m.num_vertices = f.num_vertices;
  m.faces = f.faces.cast<int>();
  m.rig_neutral = f.rig_neutral;
  m.rig_deltas = f.rig_deltas;
  m.idpca_mean = f.idpca_mean;
  m.idpca_basis = f.idpca_basis;
  m.idpca_scale = f.idpca_scale;
  m.matnorm_offset = f.matnorm_offset;
  m.matnorm_scale = f.matnorm_scale;
  m.corr_mean = f.corr_mean;
  m.corr_basis = f.corr_basis;
  m.corr_scale = f.corr_scale;
  m.corr_bfloat16 = f.corr_bfloat16;
  for (const auto& l : f.hyper) m.hyper.push_back({l.activation, l.W, l.b});
  m.main = f.main;
  return m;
}

}  // namespace

void write_sdm(const std::string& path, const SdmModel& m) {
  to_library(m).write(path);  // validates first
}

SdmModel read_sdm(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw InputError(path, "", "no such file (expected a .sdm model file)");
  try {
    return from_library(inf::ModelFile::read(path));
  } catch (const inf::Error& e) {
    throw InputError("", "", e.what());  // names the file, section and field
  }
}

Eigen::VectorXd identity_code(const SdmModel& m, const Eigen::VectorXf& neutral) {
  const Eigen::VectorXd dx = neutral.cast<double>() - m.idpca_mean.cast<double>();
  Eigen::VectorXd z = m.idpca_basis.cast<double>() * dx;
  return z.cwiseQuotient(m.idpca_scale.cast<double>());
}

Eigen::VectorXd material_code(const SdmModel& m, const Eigen::VectorXd& params) {
  return (params - m.matnorm_offset).cwiseQuotient(m.matnorm_scale);
}

Eigen::VectorXd correction(const SdmModel& m, const Eigen::VectorXd& c) {
  Eigen::VectorXd d = m.corr_mean.cast<double>();
  for (Eigen::Index k = 0; k < c.size(); ++k) d += c(k) * m.corr_basis.row(k).transpose().cast<double>();
  return d;
}

}  // namespace softdeca::train
