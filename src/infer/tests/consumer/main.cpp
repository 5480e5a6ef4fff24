// infer_consumer FILE.sdm: writes a tiny model (a triangle, one correction vector), loads it
// through the C++ and the C API, evaluates jawOpen = 1 and checks the result.
#include <cmath>
#include <cstdio>
#include <string>

#include <softdeca/infer/c_api.h>
#include <softdeca/infer/rig.hpp>

using namespace softdeca::infer;

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  ModelFile m;
  for (int s = 0; s < 52; ++s) m.blendshape_names.push_back(s == 24 ? "jawOpen" : "shape" + std::to_string(s));
  m.material_names = {"fat.youngs_kpa"};
  m.created_by = "infer_consumer";
  m.num_vertices = 3;
  m.faces.resize(1, 3);
  m.faces << 0, 1, 2;
  m.rig_neutral = Eigen::VectorXf::Zero(9);
  m.rig_neutral << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  m.rig_deltas = MatrixXfR::Zero(52, 9);
  m.rig_deltas(24, 1) = -2.0f;  // jawOpen moves vertex 0 down by 2 mm
  m.idpca_mean = m.rig_neutral;
  m.idpca_basis = MatrixXfR::Zero(1, 9);
  m.idpca_basis(0, 0) = 1.0f;
  m.idpca_scale = Eigen::VectorXf::Ones(1);
  m.matnorm_offset = Eigen::VectorXd::Constant(1, 5.0);
  m.matnorm_scale = Eigen::VectorXd::Ones(1);
  m.corr_mean = Eigen::VectorXf::Zero(9);
  m.corr_basis = MatrixXfR::Zero(1, 9);
  m.corr_basis(0, 2) = 1.0f;                 // the correction moves vertex 0 along z
  m.main = {{52, 1, Activation::identity}};  // c = theta_W . w + theta_b
  DenseLayer h;                              // theta = b (z = 0 at the defaults)
  h.W = MatrixXfR::Zero(53, 2);
  h.b = Eigen::VectorXf::Zero(53);
  h.b(24) = 0.5f;                            // c = 0.5 * w_jawOpen
  m.hyper = {h};
  try {
    m.write(argv[1]);
    Context ctx(Model::load(argv[1]));
    float w[52] = {};
    w[ctx.model().shape_index("JawOpen")] = 1.0f;
    const float* x = ctx.evaluate(w, 52);
    if (std::abs(x[1] + 2.0f) > 1e-6f || std::abs(x[2] - 0.5f) > 1e-6f) {
      std::printf("wrong positions %g %g\n", x[1], x[2]);
      return 1;
    }
  } catch (const Error& e) {
    std::printf("error: %s\n", e.what());
    return 1;
  }
  char err[256];
  sdi_model* cm = nullptr;
  if (sdi_model_load(argv[1], &cm, err, sizeof err) != SDI_OK) return 1;
  sdi_context* cc = sdi_context_create(cm);
  float w[52] = {}, x[9];
  w[sdi_shape_index(cm, "jaw_open")] = 1.0f;
  const int rc = sdi_evaluate(cc, w, 52, x);
  sdi_context_free(cc);
  sdi_model_free(cm);
  if (rc != SDI_OK || std::abs(x[2] - 0.5f) > 1e-6f) return 1;
  std::printf("consumer ok: %u vertices\n", 3u);
  return 0;
}
