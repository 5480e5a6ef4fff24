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
// admissible (the warm start falls back).
//
// Teeth ([contact] teeth = true): the model's upper and lower teeth (skull parts upper_teeth,
// lower_teeth: lhm/head_model.hpp) are the term's rigid obstacle (fem/contact.hpp set_obstacle):
// the same barrier and step bound between the lip surface and the teeth, the upper teeth at rest
// with the cranium, the lower teeth moved at every load step s by the jaw's rigid motion
// jaw_motion(weights, s) (fem/jaw.hpp) where effect "jaw" moves the mandible, so a lip cannot pass
// into or through the teeth. The motion between load steps (the teeth's and the mandible's
// skull-wrap nodes') is certified by the term's CCD on every jump (fem/contact.hpp "Prescribed
// jumps"): a load step whose jump it cannot certify is inadmissible and cut back.
//
// Eyelids ([contact] eyelids = true): per eye the skin faces within 2.25 r of the eyeball's centre
// (the model's eyes; r its mean radius): both lids, the slit, the socket lining behind them and
// the crease below the brow, where the upper lid folds in a squint. They are two more
// groups of the same surface (fem/contact.hpp: a group's pairs only among its own points), so the
// same barrier and step bound keep the upper lid from passing through the lower one and a lid's
// fold from passing through itself (blink and squint). Their nodes are always in the term's Hessian pattern (the effect is built
// before the settings are known); with eyelids = false their pairs are skipped.
//
// The lips must lie in different tets ([head] mouth_cut = true, lhm/mouth_cut.hpp): on a model
// without the cut (TetLayers::lip_side empty) the effect stops with an InputError saying so.
#include <memory>
#include <optional>

#include "core/error.hpp"
#include "fem/contact.hpp"
#include "fem/effects/effect.hpp"
#include "fem/effects/face_regions.hpp"
#include "fem/jaw.hpp"
#include "fem/parameters.hpp"
#include "lhm/geometry.hpp"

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

/// The skull faces whose three vertices are of part `part`, as a mesh of their own (empty if none).
TriMesh skull_part_mesh(const lhm::HeadModel& h, int part) {
  TriMesh m;
  if (h.skull_part.size() != h.skull.V.rows()) return m;
  std::vector<int> local(h.skull.V.rows(), -1), verts;
  std::vector<Eigen::Vector3i> faces;
  for (Eigen::Index f = 0; f < h.skull.F.rows(); ++f) {
    const auto F = h.skull.F.row(f);
    if (h.skull_part[F[0]] != part || h.skull_part[F[1]] != part || h.skull_part[F[2]] != part) continue;
    Eigen::Vector3i g;
    for (int k = 0; k < 3; ++k) {
      if (local[F[k]] < 0) local[F[k]] = static_cast<int>(verts.size()), verts.push_back(F[k]);
      g[k] = local[F[k]];
    }
    faces.push_back(g);
  }
  m.V.resize(static_cast<Eigen::Index>(verts.size()), 3);
  for (size_t i = 0; i < verts.size(); ++i) m.V.row(static_cast<Eigen::Index>(i)) = h.skull.V.row(verts[i]);
  m.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) m.F.row(static_cast<Eigen::Index>(f)) = faces[f].transpose();
  return m;
}

/// The upper and lower teeth in one mesh (upper first) and the number of upper-teeth vertices.
struct Teeth {
  TriMesh mesh;  // at rest
  Eigen::Index upper_vertices = 0;
  bool empty() const { return mesh.F.rows() == 0; }
};
Teeth model_teeth(const lhm::HeadModel& h) {
  const TriMesh upper = skull_part_mesh(h, lhm::kUpperTeeth), lower = skull_part_mesh(h, lhm::kLowerTeeth);
  Teeth t;
  if (upper.F.rows() == 0 || lower.F.rows() == 0) return t;
  t.upper_vertices = upper.V.rows();
  t.mesh.V.resize(upper.V.rows() + lower.V.rows(), 3);
  t.mesh.V << upper.V, lower.V;
  t.mesh.F.resize(upper.F.rows() + lower.F.rows(), 3);
  t.mesh.F << upper.F, (lower.F.array() + static_cast<int>(upper.V.rows())).matrix();
  return t;
}

}  // namespace

std::vector<int> contact::eyelid_faces(const lhm::HeadModel& head, std::vector<char>* left) {
  // Per eyeball (the model's eyes, split at x = 0; +X the subject's left) its centre c (the mean
  // of its vertices) and radius r (their mean distance to c); the surface: the skin within 2.25 r
  // of c, which holds both lids, their slit, the socket lining and the crease below the brow.
  std::array<Eigen::Vector3d, 2> centre{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  std::array<double, 2> radius{};
  std::array<int, 2> count{};
  const RowMatX3d& E = head.eyes.V;
  for (Eigen::Index v = 0; v < E.rows(); ++v) {
    const int e = E(v, 0) > 0.0 ? 0 : 1;
    centre[e] += E.row(v).transpose(), ++count[e];
  }
  if (count[0] == 0 || count[1] == 0) return {};
  for (int e = 0; e < 2; ++e) centre[e] /= count[e];
  for (Eigen::Index v = 0; v < E.rows(); ++v) {
    const int e = E(v, 0) > 0.0 ? 0 : 1;
    radius[e] += (E.row(v).transpose() - centre[e]).norm() / count[e];
  }
  std::vector<int> faces;
  if (left) left->clear();
  const RowMatX3i& F = head.skin.F;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int e = 0; e < 2; ++e) {
      bool inside = true;
      for (int k = 0; k < 3; ++k)
        inside = inside && (head.skin.V.row(F(f, k)).transpose() - centre[e]).norm() < 2.25 * radius[e];
      if (!inside) continue;
      faces.push_back(static_cast<int>(f));
      if (left) left->push_back(e == 0 ? 1 : 0);
      break;
    }
  return faces;
}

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
    std::vector<char> left;
    lid_faces_ = contact::eyelid_faces(p.head, &left);
    std::vector<int> all = faces;
    all.insert(all.end(), lid_faces_.begin(), lid_faces_.end());
    contact::ContactSurface surface = contact::make_contact_surface(p.head.skin, all, p.head.embedding.tet,
                                                                    p.head.embedding.bary, p.model.mesh, p.head.tets.lip_side);
    // Groups: 0 the lips, 1 the left eye's lids, 2 the right eye's (regions hold each skin vertex once).
    surface.vertex_group.assign(surface.skin_vertices.size(), 0);
    for (size_t f = 0; f < lid_faces_.size(); ++f)
      for (int k = 0; k < 3; ++k) surface.vertex_group[surface.faces(faces.size() + f, k)] = left[f] ? 1 : 2;
    for (Eigen::Index f = 0; f < surface.faces.rows(); ++f)  // the lids of an eye must form one group
      if (surface.vertex_group[surface.faces(f, 0)] != surface.vertex_group[surface.faces(f, 1)] ||
          surface.vertex_group[surface.faces(f, 0)] != surface.vertex_group[surface.faces(f, 2)])
        throw InputError("model", "skin", "effect 'contact': skin face " + std::to_string(all[f]) +
                                              " joins two pieces of the contact surface (lips, left or right eyelids)");
    for (int g = 1; g <= 2; ++g)
      for (size_t i = 0; i < surface.skin_vertices.size(); ++i)
        if (surface.vertex_group[i] == g) ++lid_vertices_[g - 1];
    term_ = std::make_shared<contact::ContactTerm>(std::move(surface));
    std::vector<int> prescribed = p.mandible_nodes;  // the jaw's motion jumps between load steps
    prescribed.insert(prescribed.end(), p.cranium_nodes.begin(), p.cranium_nodes.end());
    term_->set_prescribed_nodes(prescribed);
    p.model.node_term = term_;  // before the solver (and its matrix pattern) is built
    rest_problem_ = term_->state_problem(rest_positions(p));
    teeth_ = model_teeth(p.head);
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
    if (c.teeth && teeth_.empty())
      throw InputError("materials", "contact.teeth",
                       "the model has no teeth (skull parts upper_teeth and lower_teeth): set [contact] teeth = false");
    if (c.eyelids && (lid_vertices_[0] == 0 || lid_vertices_[1] == 0))
      throw InputError("materials", "contact.eyelids",
                       "the model has no eyeballs (HeadModel::eyes, one on each side of x = 0) to find the eyelids by: "
                       "set [contact] eyelids = false");
    if (c.eyelids != eyelids_on_) {
      eyelids_on_ = c.eyelids;
      term_->set_active_groups({true, eyelids_on_, eyelids_on_});
      if (eyelids_on_ && rest_lid_problem_.empty()) rest_lid_problem_ = lid_problem(rest_positions(p));
    }
    if (c.teeth != teeth_on_) {
      teeth_on_ = c.teeth;
      term_->set_obstacle(teeth_on_ ? teeth_.mesh.V : RowMatX3d(), teeth_on_ ? teeth_.mesh.F : RowMatX3i());
      if (teeth_on_ && rest_teeth_problem_.empty()) rest_teeth_problem_ = term_->state_problem(rest_positions(p));
    }
    weights_ = s.weights;
    settings_ = c;
    term_->reset_reference();
  }

  // The lower teeth at load step s: the mandible's rigid motion, at the mandible's fraction
  // HeadProblem::jaw_fraction, where effect "jaw" moves it (its prescribed values, written before
  // this effect's apply in registry order), else at rest.
  // At s = 0 a continuation (re)starts: its start has no reference for the jump check.
  bool holds_lip_drum() const override { return true; }  // a free drum: no solution (skull_constraints.hpp)
  void apply(double s, HeadProblem& p) override {
    if (s == 0.0) term_->reset_reference();
    if (!teeth_on_) return;
    RowMatX3d V = teeth_.mesh.V;
    bool mandible_moves = false;
    for (int n : p.mandible_nodes)
      if (p.model.prescribed_u.size() > 0 && p.model.prescribed_u.segment<3>(3 * n).cwiseAbs().maxCoeff() > 0.0)
        mandible_moves = true;
    if (mandible_moves) {
      // x + f (m_s(x) - x): the same fraction f of the motion as the mandible nodes (HeadProblem::jaw_fraction).
      const RigidMotion m = jaw_motion(p.head, weights_, s);
      for (Eigen::Index v = teeth_.upper_vertices; v < V.rows(); ++v) {
        const Eigen::Vector3d x = V.row(v).transpose();
        V.row(v) = (x + p.jaw_fraction * (m.apply(x) - x)).transpose();
      }
    }
    term_->move_obstacle(V);
  }

  // The detail layer (rig motion the tets cannot carry) is no part of the barrier: where it makes
  // the lips' skin intersect, it is reduced (fem/contact.hpp remove_detail_intersections).
  // With the teeth, first the detail of the lip vertices it puts inside them is dropped, then the
  // lips' self-intersections are removed (dropping detail can make them intersect).
  void finish_skin(const HeadProblem& p, const RowMatX3d& embedded, RowMatX3d& skin) override {
    const lhm::SurfaceQuery* teeth = nullptr;
    std::optional<lhm::SurfaceQuery> query;
    if (teeth_on_) teeth = &query.emplace(term_->obstacle_mesh());
    const int dropped = teeth ? drop_detail_inside_teeth(*teeth, embedded, skin) : 0;
    int passes = 0;
    const int reduced = contact::remove_detail_intersections(embedded, skin, p.head.skin.F, faces_, &passes);
    detail_reduced_.push_back(reduced);
    detail_passes_ = std::max(detail_passes_, passes);
    if (eyelids_on_) {  // the lids' own crossings the detail layer makes, the same way
      lid_detail_reduced_.push_back(contact::remove_detail_intersections(embedded, skin, p.head.skin.F, lid_faces_, &passes));
      detail_passes_ = std::max(detail_passes_, passes);
    }
    if (teeth) count_inside_teeth(*teeth, embedded, skin, dropped);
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
    j["teeth"] = teeth_on_;
    j["eyelids"] = eyelids_on_;
    if (eyelids_on_) {
      j["eyelid_surface"] = {{"faces", lid_faces_.size()}, {"vertices_left", lid_vertices_[0]},
                             {"vertices_right", lid_vertices_[1]},
                             {"rest_self_intersection", rest_lid_problem_}};
      j["eyelid_detail_reduced_vertices"] = lid_detail_reduced_;  // per solve
    }
    if (teeth_on_) {
      j["teeth_inside"] = teeth_inside_;
      j["rest_teeth_problem"] = rest_teeth_problem_.empty() ? "none" : rest_teeth_problem_;
    }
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

  /// "none", or the lid faces' self-intersections at node positions x (the term's order).
  std::string lid_problem(const Eigen::VectorXd& x) const {
    const RowMatX3d y = term_->surface_positions(x);
    std::vector<int> faces(lid_faces_.size());
    for (size_t f = 0; f < faces.size(); ++f) faces[f] = static_cast<int>(faces_.size() + f);
    const int n = contact::count_face_self_intersections(y, term_->surface().faces, faces);
    return n == 0 ? "none" : std::to_string(n) + " face pairs";
  }

  /// Where the detail layer puts a lip vertex inside the teeth (CGAL Side_of_triangle_mesh, the
  /// teeth where the solve ended) that the embedding keeps out, its detail is dropped (skin =
  /// embedded there). Returns their number.
  int drop_detail_inside_teeth(const lhm::SurfaceQuery& teeth, const RowMatX3d& embedded, RowMatX3d& skin) const {
    int dropped = 0;
    for (int v : term_->surface().skin_vertices)
      if (teeth.inside(skin.row(v).transpose()) && !teeth.inside(embedded.row(v).transpose()))
        skin.row(v) = embedded.row(v), ++dropped;
    return dropped;
  }
  /// Skin vertices inside the teeth: the lip surface's in the embedded and in the output skin,
  /// the others (no part of the barrier) in the output skin; per solve into the report.
  void count_inside_teeth(const lhm::SurfaceQuery& teeth, const RowMatX3d& embedded, const RowMatX3d& skin,
                          int dropped) {
    std::vector<char> lip(skin.rows(), 0);
    for (int v : term_->surface().skin_vertices) lip[v] = 1;
    int lip_embedded = 0, lip_skin = 0, other = 0;
    for (Eigen::Index v = 0; v < skin.rows(); ++v) {
      const bool in_skin = teeth.inside(skin.row(v).transpose());
      if (!lip[v]) {
        other += in_skin;
        continue;
      }
      lip_embedded += teeth.inside(embedded.row(v).transpose());
      lip_skin += in_skin;
    }
    teeth_inside_.push_back({{"lip_embedded", lip_embedded}, {"lip_skin", lip_skin}, {"other_skin", other},
                             {"detail_dropped", dropped}});
  }

  std::shared_ptr<contact::ContactTerm> term_;
  Teeth teeth_;  // at rest (empty: the model has none)
  bool teeth_on_ = false;
  std::array<double, 52> weights_{};
  Json teeth_inside_ = Json::array();  // per solve (check_teeth)
  std::string rest_teeth_problem_;
  std::vector<int> faces_;  // the lip faces (indices into head.skin.F)
  std::vector<int> lid_faces_;  // the eyelid faces of both eyes (indices into head.skin.F)
  std::array<int, 2> lid_vertices_{};  // surface vertices of the left and the right eye's lids
  bool eyelids_on_ = false;
  std::string rest_lid_problem_;
  std::vector<int> lid_detail_reduced_;
  int rest_excluded_ = -1;  // pairs closer than dhat at rest (-1: not computed yet)
  std::vector<int> detail_reduced_;
  int detail_passes_ = 0;
  ContactSettings settings_;
  std::string rest_problem_;
};

}  // namespace

std::unique_ptr<HeadEffect> make_contact_effect() { return std::make_unique<Contact>(); }

}  // namespace softdeca::fem
