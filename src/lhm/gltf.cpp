// glTF 2.0 export/import of the skin rig through tinygltf (the library's compiled
// implementation; no images are read or written, so the stb image code is switched off).
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "core/error.hpp"
#include "lhm/gltf.hpp"

namespace softdeca::lhm {

namespace {

constexpr double kMetresPerMm = 1e-3;

/// Append raw bytes to buffer 0 (4-byte aligned) and return a new buffer view over them.
int add_view(tinygltf::Model& m, const void* data, std::size_t bytes, int target) {
  auto& buf = m.buffers[0].data;
  while (buf.size() % 4) buf.push_back(0);
  const std::size_t offset = buf.size();
  buf.resize(offset + bytes);
  std::memcpy(buf.data() + offset, data, bytes);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = offset;
  view.byteLength = bytes;
  view.target = target;
  m.bufferViews.push_back(view);
  return static_cast<int>(m.bufferViews.size()) - 1;
}

/// Float VEC3 accessor over P (#P by 3, already in metres), with the min/max glTF requires.
int add_vec3(tinygltf::Model& m, const RowMatX3d& P) {
  const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> Pf = P.cast<float>();
  tinygltf::Accessor acc;
  acc.bufferView = add_view(m, Pf.data(), sizeof(float) * Pf.size(), TINYGLTF_TARGET_ARRAY_BUFFER);
  acc.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  acc.type = TINYGLTF_TYPE_VEC3;
  acc.count = static_cast<std::size_t>(P.rows());
  const Eigen::RowVector3f lo = Pf.colwise().minCoeff(), hi = Pf.colwise().maxCoeff();
  acc.minValues = {lo(0), lo(1), lo(2)};
  acc.maxValues = {hi(0), hi(1), hi(2)};
  m.accessors.push_back(acc);
  return static_cast<int>(m.accessors.size()) - 1;
}

/// Read accessor `index` as doubles, `comps` components per element (#count by comps).
Eigen::MatrixXd read_accessor(const tinygltf::Model& m, int index, int comps, const std::string& file,
                              const std::string& what) {
  if (index < 0 || index >= static_cast<int>(m.accessors.size()))
    throw InputError(file, what, "accessor index out of range");
  const auto& acc = m.accessors[index];
  if (acc.sparse.isSparse) throw InputError(file, what, "sparse accessors are not supported");
  if (tinygltf::GetNumComponentsInType(acc.type) != comps)
    throw InputError(file, what, "expected " + std::to_string(comps) + " components per element");
  if (acc.bufferView < 0 || acc.bufferView >= static_cast<int>(m.bufferViews.size()))
    throw InputError(file, what, "accessor has no buffer view");
  const auto& view = m.bufferViews[acc.bufferView];
  const auto& buf = m.buffers.at(view.buffer).data;
  const int csize = tinygltf::GetComponentSizeInBytes(acc.componentType);
  if (csize <= 0) throw InputError(file, what, "unknown component type");
  const std::size_t stride = view.byteStride ? view.byteStride : static_cast<std::size_t>(csize * comps);
  const std::size_t start = view.byteOffset + acc.byteOffset;
  if (acc.count > 0 && start + stride * (acc.count - 1) + csize * comps > buf.size())
    throw InputError(file, what, "accessor runs past the end of its buffer");
  Eigen::MatrixXd out(static_cast<Eigen::Index>(acc.count), comps);
  for (std::size_t i = 0; i < acc.count; ++i)
    for (int c = 0; c < comps; ++c) {
      const unsigned char* p = buf.data() + start + i * stride + c * csize;
      double v = 0;
      switch (acc.componentType) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: { float f; std::memcpy(&f, p, 4); v = f; break; }
        case TINYGLTF_COMPONENT_TYPE_DOUBLE: { double d; std::memcpy(&d, p, 8); v = d; break; }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { std::uint32_t u; std::memcpy(&u, p, 4); v = u; break; }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { std::uint16_t u; std::memcpy(&u, p, 2); v = u; break; }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: v = *p; break;
        default: throw InputError(file, what, "unsupported component type");
      }
      out(static_cast<Eigen::Index>(i), c) = v;
    }
  return out;
}

}  // namespace

namespace {

/// The skin as one mesh/primitive/node with `rig`'s morph targets (names in extras.targetNames).
tinygltf::Model rig_model(const TriMesh& skin, const Blendshapes& rig) {
  if (rig.names.size() != rig.deltas.size()) throw std::logic_error("write_rig_glb: names and deltas differ in count");
  tinygltf::Model m;
  m.asset.version = "2.0";
  m.asset.generator = "softdeca";
  m.buffers.resize(1);

  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  prim.attributes["POSITION"] = add_vec3(m, skin.V * kMetresPerMm);
  prim.attributes["NORMAL"] = add_vec3(m, vertex_normals(skin));
  const Eigen::Matrix<std::uint32_t, Eigen::Dynamic, 3, Eigen::RowMajor> Fi = skin.F.cast<std::uint32_t>();
  tinygltf::Accessor idx;
  idx.bufferView = add_view(m, Fi.data(), sizeof(std::uint32_t) * Fi.size(), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  idx.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
  idx.type = TINYGLTF_TYPE_SCALAR;
  idx.count = static_cast<std::size_t>(Fi.size());
  m.accessors.push_back(idx);
  prim.indices = static_cast<int>(m.accessors.size()) - 1;

  tinygltf::Value::Array names;
  tinygltf::Mesh mesh;
  mesh.name = "skin";
  for (std::size_t i = 0; i < rig.deltas.size(); ++i) {
    if (rig.deltas[i].rows() != skin.V.rows()) throw std::logic_error("write_rig_glb: delta has the wrong vertex count");
    prim.targets.push_back({{"POSITION", add_vec3(m, rig.deltas[i] * kMetresPerMm)}});
    names.emplace_back(rig.names[i]);
    mesh.weights.push_back(0.0);
  }
  mesh.primitives.push_back(prim);
  tinygltf::Value::Object extras;
  extras["targetNames"] = tinygltf::Value(names);
  mesh.extras = tinygltf::Value(extras);
  m.meshes.push_back(mesh);

  tinygltf::Node node;
  node.mesh = 0;
  node.name = "skin";
  m.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  m.scenes.push_back(scene);
  m.defaultScene = 0;
  return m;
}

void write_glb(tinygltf::Model& m, const std::filesystem::path& path) {
  tinygltf::TinyGLTF gltf;
  if (!gltf.WriteGltfSceneToFile(&m, path.string(), /*embedImages=*/false, /*embedBuffers=*/true,
                                 /*prettyPrint=*/false, /*writeBinary=*/true))
    throw std::runtime_error("cannot write glTF file " + path.string());
}

}  // namespace

void write_rig_glb(const std::filesystem::path& path, const TriMesh& skin, const Blendshapes& rig) {
  tinygltf::Model m = rig_model(skin, rig);
  write_glb(m, path);
}

void write_animation_glb(const std::filesystem::path& path, const TriMesh& skin, const std::vector<RowMatX3d>& frames,
                         const std::vector<double>& times) {
  if (frames.size() != times.size() || frames.empty())
    throw std::logic_error("write_animation_glb: one time per frame, at least one frame");
  Blendshapes targets;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (frames[i].rows() != skin.V.rows()) throw std::logic_error("write_animation_glb: frame has the wrong vertex count");
    if (i > 0 && !(times[i] > times[i - 1])) throw std::logic_error("write_animation_glb: times must increase");
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06zu", i);
    targets.names.emplace_back(name);
    targets.deltas.push_back(frames[i] - skin.V);
  }
  tinygltf::Model m = rig_model(skin, targets);

  // Sampler: input = the frame times, output = #frames x #targets weights (one-hot per key).
  const std::size_t n = frames.size();
  std::vector<float> t(times.begin(), times.end()), w(n * n, 0.0f);
  for (std::size_t i = 0; i < n; ++i) w[i * n + i] = 1.0f;
  tinygltf::Accessor input;
  input.bufferView = add_view(m, t.data(), sizeof(float) * t.size(), 0);
  input.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  input.type = TINYGLTF_TYPE_SCALAR;
  input.count = n;
  input.minValues = {t.front()};
  input.maxValues = {t.back()};
  m.accessors.push_back(input);
  tinygltf::Accessor output;
  output.bufferView = add_view(m, w.data(), sizeof(float) * w.size(), 0);
  output.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  output.type = TINYGLTF_TYPE_SCALAR;
  output.count = w.size();
  m.accessors.push_back(output);
  tinygltf::Animation anim;
  anim.name = "sequence";
  tinygltf::AnimationSampler sampler;
  sampler.input = static_cast<int>(m.accessors.size()) - 2;
  sampler.output = static_cast<int>(m.accessors.size()) - 1;
  sampler.interpolation = "STEP";
  anim.samplers.push_back(sampler);
  tinygltf::AnimationChannel channel;
  channel.sampler = 0;
  channel.target_node = 0;
  channel.target_path = "weights";
  anim.channels.push_back(channel);
  m.animations.push_back(anim);
  write_glb(m, path);
}

GltfRig read_rig_gltf(const std::filesystem::path& path) {
  const std::string file = path.string();
  tinygltf::Model m;
  tinygltf::TinyGLTF gltf;
  std::string err, warn;
  const std::string ext = path.extension().string();
  const bool ok = (ext == ".gltf") ? gltf.LoadASCIIFromFile(&m, &err, &warn, file)
                                   : gltf.LoadBinaryFromFile(&m, &err, &warn, file);
  if (!ok) throw InputError(file, "", "cannot read glTF: " + (err.empty() ? std::string("unknown error") : err));
  if (m.meshes.empty() || m.meshes[0].primitives.empty()) throw InputError(file, "meshes", "no mesh primitive");
  const auto& mesh = m.meshes[0];
  const auto& prim = mesh.primitives[0];
  if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1)
    throw InputError(file, "meshes[0].primitives[0].mode", "expected triangles (4)");
  const auto pos = prim.attributes.find("POSITION");
  if (pos == prim.attributes.end()) throw InputError(file, "meshes[0].primitives[0]", "no POSITION attribute");

  GltfRig rig;
  rig.mesh.V = read_accessor(m, pos->second, 3, file, "POSITION") / kMetresPerMm;
  const Eigen::Index nv = rig.mesh.V.rows();
  Eigen::MatrixXd F;
  if (prim.indices >= 0) {
    F = read_accessor(m, prim.indices, 1, file, "indices");
  } else {
    F.resize(nv, 1);
    for (Eigen::Index i = 0; i < nv; ++i) F(i, 0) = static_cast<double>(i);
  }
  if (F.rows() % 3) throw InputError(file, "indices", "index count is not a multiple of 3");
  rig.mesh.F.resize(F.rows() / 3, 3);
  for (Eigen::Index i = 0; i < F.rows(); ++i) {
    if (F(i, 0) >= static_cast<double>(nv)) throw InputError(file, "indices", "vertex index out of range");
    rig.mesh.F(i / 3, i % 3) = static_cast<int>(F(i, 0));
  }
  if (!rig.mesh.V.allFinite()) throw InputError(file, "POSITION", "non-finite coordinates");

  std::vector<std::string> names;
  if (mesh.extras.Has("targetNames") && mesh.extras.Get("targetNames").IsArray()) {
    const auto& arr = mesh.extras.Get("targetNames");
    for (std::size_t i = 0; i < arr.ArrayLen(); ++i) names.push_back(arr.Get(static_cast<int>(i)).Get<std::string>());
  }
  for (std::size_t t = 0; t < prim.targets.size(); ++t) {
    const auto tp = prim.targets[t].find("POSITION");
    if (tp == prim.targets[t].end()) throw InputError(file, "targets[" + std::to_string(t) + "]", "no POSITION");
    RowMatX3d D = read_accessor(m, tp->second, 3, file, "targets[" + std::to_string(t) + "].POSITION") / kMetresPerMm;
    if (D.rows() != nv) throw InputError(file, "targets[" + std::to_string(t) + "]", "vertex count differs from POSITION");
    if (!D.allFinite()) throw InputError(file, "targets[" + std::to_string(t) + "]", "non-finite offsets");
    rig.targets.deltas.push_back(std::move(D));
    rig.targets.names.push_back(t < names.size() ? names[t] : "target_" + std::to_string(t));
  }
  return rig;
}

std::vector<GltfMesh> read_gltf_meshes(const std::filesystem::path& path) {
  const std::string file = path.string();
  tinygltf::Model m;
  tinygltf::TinyGLTF gltf;
  std::string err, warn;
  const bool ok = path.extension() == ".gltf" ? gltf.LoadASCIIFromFile(&m, &err, &warn, file)
                                              : gltf.LoadBinaryFromFile(&m, &err, &warn, file);
  if (!ok) throw InputError(file, "", "cannot read glTF: " + (err.empty() ? std::string("unknown error") : err));
  std::vector<GltfMesh> out;
  for (std::size_t k = 0; k < m.meshes.size(); ++k) {
    const auto& mesh = m.meshes[k];
    const std::string where = "meshes[" + std::to_string(k) + "]";
    GltfMesh g;
    g.name = mesh.name;
    for (const auto& node : m.nodes)
      if (g.name.empty() && node.mesh == static_cast<int>(k)) g.name = node.name;
    if (g.name.empty()) g.name = "mesh_" + std::to_string(k);
    std::vector<std::string> names;
    if (mesh.extras.Has("targetNames") && mesh.extras.Get("targetNames").IsArray()) {
      const auto& arr = mesh.extras.Get("targetNames");
      for (std::size_t i = 0; i < arr.ArrayLen(); ++i)
        names.push_back(arr.Get(static_cast<int>(i)).IsString() ? arr.Get(static_cast<int>(i)).Get<std::string>() : "");
    }
    std::vector<Eigen::MatrixXd> Vs, Fs;
    std::vector<std::vector<Eigen::MatrixXd>> Ds;
    for (std::size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
      const auto& prim = mesh.primitives[pi];
      const std::string pw = where + ".primitives[" + std::to_string(pi) + "]";
      if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) continue;  // points, lines: not a surface
      const auto pos = prim.attributes.find("POSITION");
      if (pos == prim.attributes.end()) throw InputError(file, pw, "no POSITION attribute");
      Vs.push_back(read_accessor(m, pos->second, 3, file, pw + ".POSITION"));
      if (!Vs.back().allFinite()) throw InputError(file, pw + ".POSITION", "non-finite coordinates (expected finite numbers)");
      const Eigen::Index nv = Vs.back().rows();
      if (prim.indices >= 0) {
        Fs.push_back(read_accessor(m, prim.indices, 1, file, pw + ".indices"));
      } else {
        Fs.emplace_back(nv, 1);
        for (Eigen::Index i = 0; i < nv; ++i) Fs.back()(i, 0) = static_cast<double>(i);
      }
      if (Fs.back().rows() % 3) throw InputError(file, pw + ".indices", "index count is not a multiple of 3");
      if (Fs.back().size() && (Fs.back().maxCoeff() >= static_cast<double>(nv) || Fs.back().minCoeff() < 0))
        throw InputError(file, pw + ".indices", "vertex index out of range (expected 0.." + std::to_string(nv - 1) + ")");
      if (!Ds.empty() && prim.targets.size() != Ds.front().size())
        throw InputError(file, pw + ".targets", "primitives of one mesh have different morph-target counts");
      Ds.emplace_back();
      for (std::size_t t = 0; t < prim.targets.size(); ++t) {
        const std::string tw = pw + ".targets[" + std::to_string(t) + "]";
        const auto tp = prim.targets[t].find("POSITION");
        if (tp == prim.targets[t].end()) {
          Ds.back().push_back(Eigen::MatrixXd::Zero(nv, 3));
          continue;
        }
        Ds.back().push_back(read_accessor(m, tp->second, 3, file, tw + ".POSITION"));
        if (Ds.back().back().rows() != nv) throw InputError(file, tw, "vertex count differs from POSITION");
        if (!Ds.back().back().allFinite()) throw InputError(file, tw, "non-finite offsets (expected finite numbers)");
      }
    }
    if (Vs.empty()) continue;
    Eigen::Index nv = 0, nf = 0;
    for (std::size_t i = 0; i < Vs.size(); ++i) nv += Vs[i].rows(), nf += Fs[i].rows() / 3;
    g.V.resize(nv, 3);
    g.F.resize(nf, 3);
    const std::size_t nt = Ds.front().size();
    g.deltas.assign(nt, RowMatX3d(nv, 3));
    Eigen::Index ov = 0, of = 0;
    for (std::size_t i = 0; i < Vs.size(); ++i) {
      g.V.middleRows(ov, Vs[i].rows()) = Vs[i];
      for (std::size_t t = 0; t < nt; ++t) g.deltas[t].middleRows(ov, Vs[i].rows()) = Ds[i][t];
      for (Eigen::Index j = 0; j < Fs[i].rows(); ++j) g.F(of + j / 3, j % 3) = static_cast<int>(Fs[i](j, 0)) + static_cast<int>(ov);
      ov += Vs[i].rows();
      of += Fs[i].rows() / 3;
    }
    for (std::size_t t = 0; t < nt; ++t)
      g.target_names.push_back(t < names.size() && !names[t].empty() ? names[t] : "target_" + std::to_string(t));
    out.push_back(std::move(g));
  }
  if (out.empty()) throw InputError(file, "meshes", "no triangle mesh (expected at least one mesh with triangles)");
  return out;
}

}  // namespace softdeca::lhm
