#pragma once
// The layered head model (LHM, paper Sec. 3.1; DESIGN.md §3): everything later stages need,
// stored in one folder (model.h5 plus viewable OBJ/VTU/GLB files).
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "core/mesh.hpp"

namespace softdeca::lhm {

/// Version of the template generator and of model.h5's layout; bump on any change that alters
/// the generated geometry or the file layout.
inline constexpr int kTemplateVersion = 3;  // 2: skull wrap kept below the visible skin; 3: spine part, wider jaw (issue 11)

/// Skull parts (per skull vertex and per skull-wrap node).
/// kSpine (template version >= 3): the cervical column below the skull base, its own part so
/// that the skull (cranium + mandible) measures like a skull; fixed like the cranium (its
/// skull-wrap vertices are kCranium, its tet nodes kCraniumNode).
enum SkullPart : int { kCranium = 0, kMandible = 1, kUpperTeeth = 2, kLowerTeeth = 3, kSpine = 4 };
inline constexpr int kNumSkullParts = 5;
/// Part names as in skull.obj's groups and summary.json, indexed by SkullPart.
inline constexpr const char* kSkullPartNames[kNumSkullParts] = {"cranium", "mandible", "upper_teeth",
                                                                 "lower_teeth", "spine"};

/// Tissue regions (per tet).
enum Region : int { kFat = 0, kMuscleLayer = 1 };

/// Node classes of the FEM mesh (per tet node).
enum NodeClass : int {
  kFreeNode = 0,      ///< unknown of the FEM
  kCraniumNode = 1,   ///< on the skull wrap over the cranium: fixed
  kMandibleNode = 2,  ///< on the skull wrap over the mandible: rigid jaw motion
};

/// One facial muscle: a closed tube from its origin (on bone) to its insertion (near the skin).
struct Muscle {
  std::string name;      ///< e.g. "zygomaticus_major_L"
  std::string group;     ///< e.g. "zygomaticus_major" (one of the 15+ groups of DESIGN §3)
  int side = 0;          ///< -1 right, 0 midline, +1 left (subject's left = +X)
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();     ///< mm
  Eigen::Vector3d insertion = Eigen::Vector3d::Zero();  ///< mm
  int first_face = 0, num_faces = 0;  ///< face range in HeadModel::muscles
};

/// A named landmark on the skin (vertex index) with its skull counterpart.
struct Landmark {
  std::string name;  ///< forehead, nasion, nose_tip, cheek_L, upper_lip, ..., temple_L
  int skin_vertex = -1;
  Eigen::Vector3d skull_point = Eigen::Vector3d::Zero();  ///< nearest skull point (mm)
};

/// Barycentric embedding of the detailed skin in the tet mesh.
///   tet   #S      containing (or nearest) tet per skin vertex
///   bary  #S by 4 barycentric coordinates (sum 1; all >= 0 when inside)
///   dist  #S      distance (mm) to the tet when outside every tet, else 0
struct Embedding {
  Eigen::VectorXi tet;
  Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor> bary;
  Eigen::VectorXd dist;
  int num_outside = 0;
  double max_outside_distance = 0.0;
};

/// The tetrahedral layers between the wraps.
///   mesh.V       #N by 3 nodes; mesh.T #T by 4
///   region       #T  Region
///   muscle       #T  muscle index into HeadModel::muscle_table, or -1
///   fibre        #T by 3 unit fibre direction (muscle tets; zero elsewhere)
///   layer        #T  radial layer index, 0 = innermost (next to the skull wrap)
///   node_class   #N  NodeClass
///   lip_side     #N  after lhm::cut_mouth (not stored in model.h5): +1 nodes of upper-lip tets only,
///                    -1 of lower-lip tets only, 0 else; empty on a closed model
struct TetLayers {
  TetMesh mesh;
  Eigen::VectorXi region;
  Eigen::VectorXi muscle;
  RowMatX3d fibre;
  Eigen::VectorXi layer;
  Eigen::VectorXi node_class;
  Eigen::VectorXi lip_side;
  int layers_per_tissue = 1;
};

/// Linear ARKit rig: skin(w) = skin + sum_i w_i * deltas[i]. deltas[i] is #S by 3.
/// Jaw blendshapes also carry the mandible rotation they stand for (radians about the condyle
/// axis for jawOpen, mm translation for jawForward, radians about Y for jawLeft/Right).
struct Blendshapes {
  std::vector<std::string> names;  ///< the 52 canonical ARKit names, Apple's order
  std::vector<RowMatX3d> deltas;   ///< 52 entries, each #S by 3 (mm)
};

/// The whole layered head model of one identity.
struct HeadModel {
  std::string identity = "template";  ///< "template" or the identity's name
  TriMesh skin;          ///< detailed skin (template topology), with eye openings, mouth cavity
  TriMesh eyes;          ///< both eyeballs
  TriMesh skull;         ///< cranium + mandible + teeth + spine
  Eigen::VectorXi skull_part;  ///< #skull.V SkullPart
  TriMesh muscles;       ///< all muscles in one mesh (face ranges per muscle)
  std::vector<Muscle> muscle_table;
  TriMesh skin_wrap, muscle_wrap, skull_wrap;  ///< one shared triangulation (same F)
  Eigen::VectorXi skull_wrap_part;  ///< #wrap.V: kCranium or kMandible per skull-wrap vertex
  TetLayers tets;
  Embedding embedding;
  std::vector<Landmark> landmarks;
  Blendshapes blendshapes;
  Eigen::Vector3d jaw_pivot = Eigen::Vector3d::Zero();  ///< midpoint of the condyles (mm)
  Eigen::Vector3d jaw_axis = Eigen::Vector3d::UnitX();  ///< condyle axis (unit)
  int level = 4;  ///< icosphere subdivision level of the wraps
};

/// Save to DIR/model.h5 (the machine-readable model) — see docs/model-format.md.
void save_model(const HeadModel& model, const std::filesystem::path& dir);
/// Load DIR/model.h5; throws InputError naming the file and field on anything missing or wrong.
HeadModel load_model(const std::filesystem::path& dir);

}  // namespace softdeca::lhm
