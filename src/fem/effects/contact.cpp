// Effect "contact": the lips may press, roll and close onto each other without passing through.
// The contact surface is the skin faces whose three vertices lie in the face region "lips"
// (effects/face_regions.hpp: nearest anchor upper_lip, lower_lip or a mouth corner), which holds
// both lips' outer and inner (vermilion and mucosa) skin around the slit: where mouthPress,
// mouthRoll and mouthClose bring skin onto skin. On it, fem/contact.hpp's IPC barrier
//     E_c = sum_{pairs, d < dhat} -kappa (d^2 - dhat^2)^2 ln(d^2 / dhat^2)
// over point-triangle and edge-edge pairs without a common vertex, as the model's node-set term
// (model.hpp), and every Newton direction is shortened to its additive-CCD bound (the solver's
// line-search pre-check), so no iterate passes the surface through itself. Constant over the load
// steps (a barrier needs no ramp). A solve whose start self-intersects on this surface is not
// admissible (the warm start falls back). Not in contact: the eyelids and the teeth (the skull's
// teeth are no FEM surface).
//
// The lips must lie in different tets ([head] mouth_cut = true, lhm/mouth_cut.hpp): on a model
// without the cut (TetLayers::lip_side empty) the effect stops with an InputError saying so.
#include <memory>

#include "core/error.hpp"
#include "fem/contact.hpp"
#include "fem/effects/effect.hpp"
#include "fem/effects/face_regions.hpp"
#include "fem/parameters.hpp"

namespace softdeca::fem {
namespace {

/// InputError on a closed model (no mouth cut: TetLayers::lip_side empty), whose slit runs
/// inside shared tets, so the lips cannot part.
void check_mouth_cut(const lhm::HeadModel& h) {
  if (h.tets.lip_side.size() == 0)
    throw InputError("scene", "effects",
                     "effect 'contact' needs the upper and lower lip in different tets, but the model's mouth is not "
                     "cut: set [head] mouth_cut = true");
}

}  // namespace

std::vector<int> contact::lip_faces(const lhm::HeadModel& head) {
  const FaceRegions regions = face_regions(head);
  const int lips = face_region_index("lips", "model", "face regions");
  std::vector<int> faces;
  const RowMatX3i& F = head.skin.F;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    if (regions.skin[F(f, 0)] == lips && regions.skin[F(f, 1)] == lips && regions.skin[F(f, 2)] == lips)
      faces.push_back(static_cast<int>(f));
  return faces;
}

namespace {

class Contact : public HeadEffect {
 public:
  void build(HeadProblem& p) override {
    check_mouth_cut(p.head);
    faces_ = contact::lip_faces(p.head);
    const std::vector<int>& faces = faces_;
    if (faces.empty()) throw InputError("model", "skin", "effect 'contact': no skin face in the face region 'lips'");
    term_ = std::make_shared<contact::ContactTerm>(contact::make_contact_surface(
        p.head.skin, faces, p.head.embedding.tet, p.head.embedding.bary, p.model.mesh, p.head.tets.lip_side));
    p.model.node_term = term_;  // before the solver (and its matrix pattern) is built
    rest_problem_ = term_->state_problem(rest_positions(p));
  }

  void begin_sample(HeadProblem& p, const SampleSetup& s) override {
    const ContactSettings& c = s.materials.contact;
    scene_parameter("contact", "dhat_mm").check(c.dhat_mm, "materials", "contact.dhat_mm");
    scene_parameter("contact", "stiffness").check(c.stiffness, "materials", "contact.stiffness");
    if (c.dhat_mm != settings_.dhat_mm || rest_excluded_ < 0) {
      term_->set_parameters(c.dhat_mm, c.stiffness);
      rest_excluded_ = term_->exclude_rest_pairs(rest_positions(p));
    }
    term_->set_parameters(c.dhat_mm, c.stiffness);
    settings_ = c;
  }

  // The detail layer (rig motion the tets cannot carry) is no part of the barrier: where it makes
  // the lips' skin intersect, it is reduced (fem/contact.hpp remove_detail_intersections).
  void finish_skin(const HeadProblem& p, const RowMatX3d& embedded, RowMatX3d& skin) override {
    int passes = 0;
    const int reduced = contact::remove_detail_intersections(embedded, skin, p.head.skin.F, faces_, &passes);
    detail_reduced_.push_back(reduced);
    detail_passes_ = std::max(detail_passes_, passes);
  }

  Json report() const override {
    Json j = term_ ? term_->report() : Json::object();
    j["detail_reduced_vertices"] = detail_reduced_;  // per solve
    j["detail_max_passes"] = detail_passes_;
    if (term_) {
      const auto& s = term_->surface();
      j["surface"] = {{"faces", s.faces.rows()}, {"vertices", s.skin_vertices.size()}, {"edges", s.edges.size()},
                      {"nodes", s.nodes.size()}};
      j["rest_self_intersection"] = rest_problem_.empty() ? "none" : rest_problem_;
    }
    j["rest_close_pairs_excluded"] = rest_excluded_;
    j["dhat_mm"] = settings_.dhat_mm;
    j["stiffness_N_mm"] = settings_.stiffness;
    return j;
  }

 private:
  Eigen::VectorXd rest_positions(const HeadProblem& p) const {
    const auto& nodes = term_->nodes();
    Eigen::VectorXd x(3 * nodes.size());
    for (size_t i = 0; i < nodes.size(); ++i) x.segment<3>(3 * i) = p.model.mesh.V.row(nodes[i]).transpose();
    return x;
  }

  std::shared_ptr<contact::ContactTerm> term_;
  std::vector<int> faces_;  // the lip faces (indices into head.skin.F)
  int rest_excluded_ = -1;  // pairs closer than dhat at rest (-1: not computed yet)
  std::vector<int> detail_reduced_;
  int detail_passes_ = 0;
  ContactSettings settings_;
  std::string rest_problem_;
};

}  // namespace

std::unique_ptr<HeadEffect> make_contact_effect() { return std::make_unique<Contact>(); }

}  // namespace softdeca::fem
