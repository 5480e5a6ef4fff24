// softdeca-animate MODEL.sdm TAKE.csv --out DIR [--rig FILE.sdrig] [--stride n] [--frames n]
//                  [--missing-shapes error|zero]
// Animates a Live Link Face CSV take (header Timecode,BlendShapeCount,EyeBlinkLeft,...) with a
// trained model and writes one OBJ per frame (DIR/frame_NNNNNN.obj, the model's faces) and
// DIR/summary.json (frames, evaluate() ms per frame mean / p95 / min, model sizes, output files).
// Output is staged as by the softdeca commands: frames go into a hidden folder beside DIR, which
// replaces DIR (only if DIR is absent, empty or holds a summary.json) when every frame is written.
// Exit codes: 0 done, 1 a failure while running, 2 bad input (the message names the file, the
// line and the column). A take without a column for one of the model's shapes is bad input naming
// them all, unless --missing-shapes zero holds them at 0 (a note per shape).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "softdeca/infer/rig.hpp"

namespace fs = std::filesystem;
using softdeca::infer::Context;
using softdeca::infer::Error;
using softdeca::infer::Model;

namespace {

struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Options {
  std::string model, take, out, rig;
  long stride = 1, frames = -1;
  bool zero_missing_shapes = false;  // --missing-shapes zero
};

long positive(const std::string& flag, const char* text) {
  char* end = nullptr;
  const long n = std::strtol(text, &end, 10);
  if (*text == '\0' || *end != '\0' || n < 1) throw BadInput(flag + ": '" + text + "' (expected an integer >= 1)");
  return n;
}

Options parse_args(int argc, char** argv) {
  Options o;
  std::vector<std::string> positional;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) throw BadInput(a + ": missing value");
      return argv[++i];
    };
    if (a == "--out") o.out = value();
    else if (a == "--rig") o.rig = value();
    else if (a == "--stride") o.stride = positive(a, value());
    else if (a == "--frames") o.frames = positive(a, value());
    else if (a == "--missing-shapes") {
      const std::string v = value();
      if (v != "error" && v != "zero") throw BadInput(a + ": '" + v + "' (expected error or zero)");
      o.zero_missing_shapes = v == "zero";
    }
    else if (a == "-h" || a == "--help") throw BadInput("");
    else if (!a.empty() && a[0] == '-') throw BadInput("unknown option " + a);
    else positional.push_back(a);
  }
  if (positional.size() != 2 || o.out.empty()) throw BadInput("expected MODEL.sdm TAKE.csv --out DIR");
  o.model = positional[0];
  o.take = positional[1];
  return o;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string c;
  while (std::getline(ss, c, ',')) {
    while (!c.empty() && (c.back() == '\r' || c.back() == ' ')) c.pop_back();
    cells.push_back(c);
  }
  return cells;
}

bool is_pose_column(const std::string& name) {
  for (const char* p : {"HeadYaw", "HeadPitch", "HeadRoll", "LeftEyeYaw", "LeftEyePitch", "LeftEyeRoll",
                        "RightEyeYaw", "RightEyePitch", "RightEyeRoll"})
    if (name == p) return true;
  return false;
}

/// The take's frames as 52 weights each (shapes without a column: bad input, or 0 with
/// --missing-shapes zero).
std::vector<std::vector<float>> read_take(const Options& o, const Model& model) {
  std::ifstream in(o.take);
  if (!in) throw BadInput(o.take + ": cannot open the file");
  std::string line;
  if (!std::getline(in, line)) throw BadInput(o.take + ": empty file (expected a Live Link Face CSV header)");
  const std::vector<std::string> header = split(line);
  std::vector<int> column_shape(header.size(), -1);
  std::vector<bool> covered(model.num_shapes(), false);
  int ignored = 0;
  for (std::size_t c = 0; c < header.size(); ++c) {
    if (c < 2 && (header[c] == "Timecode" || header[c] == "BlendShapeCount")) continue;
    if (is_pose_column(header[c])) { ++ignored; continue; }
    column_shape[c] = model.shape_index(header[c]);
    if (column_shape[c] < 0)
      throw BadInput(o.take + ": line 1, column " + std::to_string(c + 1) + ": '" + header[c] +
                     "' is no ARKit blendshape name (expected a Live Link Face CSV header)");
    covered[std::size_t(column_shape[c])] = true;
  }
  if (ignored > 0) std::cout << "note: " << ignored << " head/eye rotation columns ignored (the rig has no head or eye pose)\n";
  std::string missing;
  std::size_t n_missing = 0;
  for (std::size_t s = 0; s < covered.size(); ++s)
    if (!covered[s]) {
      missing += (n_missing++ ? ", " : "") + model.blendshape_names()[s];
      if (o.zero_missing_shapes) std::cout << "note: no column for " << model.blendshape_names()[s] << ", held at 0\n";
    }
  if (n_missing > 0 && !o.zero_missing_shapes)
    throw BadInput(o.take + ": line 1: no column for " + std::to_string(n_missing) + " of the model's " +
                   std::to_string(covered.size()) + " shapes: " + missing + " (--missing-shapes zero holds them at 0)");

  std::vector<std::vector<float>> frames;
  long row = 0;
  for (long lineno = 2; std::getline(in, line); ++lineno) {
    if (line.empty() || line == "\r") continue;
    if (row++ % o.stride != 0) continue;
    if (o.frames > 0 && long(frames.size()) >= o.frames) break;
    const std::vector<std::string> cells = split(line);
    if (cells.size() != header.size())
      throw BadInput(o.take + ": line " + std::to_string(lineno) + ": " + std::to_string(cells.size()) +
                     " cells (expected " + std::to_string(header.size()) + " as in the header)");
    std::vector<float> w(model.num_shapes(), 0.0f);
    for (std::size_t c = 0; c < cells.size(); ++c) {
      if (column_shape[c] < 0) continue;
      char* end = nullptr;
      const double x = std::strtod(cells[c].c_str(), &end);
      const std::string where = o.take + ": line " + std::to_string(lineno) + ", column " +
                                std::to_string(c + 1) + " (" + header[c] + ")";
      if (cells[c].empty() || *end != '\0') throw BadInput(where + ": '" + cells[c] + "' is not a number");
      if (!std::isfinite(x) || x < 0.0 || x > 1.0)
        throw BadInput(where + ": weight " + cells[c] + " (expected 0..1)");
      w[std::size_t(column_shape[c])] = float(x);
    }
    frames.push_back(std::move(w));
  }
  if (frames.empty()) throw BadInput(o.take + ": no frames (expected rows after the header)");
  return frames;
}

void write_obj(const fs::path& path, const Model& model, const float* x) {
  std::FILE* f = std::fopen(path.string().c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path.string());
  for (std::uint32_t v = 0; v < model.num_vertices(); ++v)
    std::fprintf(f, "v %.5f %.5f %.5f\n", x[3 * v], x[3 * v + 1], x[3 * v + 2]);
  const auto& F = model.faces();
  for (Eigen::Index i = 0; i < F.rows(); ++i) std::fprintf(f, "f %u %u %u\n", F(i, 0) + 1, F(i, 1) + 1, F(i, 2) + 1);
  if (std::fclose(f) != 0) throw std::runtime_error("cannot write " + path.string());
}

/// `s` as a JSON string literal.
std::string quote(const std::string& s) {
  std::string q = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') { q += '\\'; q += char(c); }
    else if (c < 0x20) { char u[8]; std::snprintf(u, sizeof u, "\\u%04x", c); q += u; }
    else q += char(c);
  }
  return q + "\"";
}

const char* kernel_name(softdeca::infer::CorrectionKernel k) {
  switch (k) {
    case softdeca::infer::CorrectionKernel::dense: return "dense";
    case softdeca::infer::CorrectionKernel::support: return "support";
    case softdeca::infer::CorrectionKernel::sparse: return "sparse";
    case softdeca::infer::CorrectionKernel::support_i16: return "support_i16";
    case softdeca::infer::CorrectionKernel::fused_i16: return "fused_i16";
    case softdeca::infer::CorrectionKernel::fused_bf16: return "fused_bf16";
    default: return "automatic";
  }
}

/// Nearest-rank p-quantile (0 < p <= 1) of a non-empty sample.
double quantile(std::vector<double> x, double p) {
  std::sort(x.begin(), x.end());
  const std::size_t rank = std::size_t(std::ceil(p * double(x.size())));
  return x[std::min(x.size(), std::max<std::size_t>(rank, 1)) - 1];
}

/// The staging folder beside `out` (.NAME.staging-PID) after checking that `out` may be replaced.
fs::path staging_for(const fs::path& out) {
  if (fs::exists(out)) {
    if (!fs::is_directory(out)) throw BadInput(out.string() + ": not a folder (expected --out DIR)");
    if (!fs::is_empty(out) && !fs::exists(out / "summary.json"))
      throw BadInput(out.string() + ": a folder that holds no summary.json (not an earlier output; refusing to replace it)");
  }
  const fs::path abs = fs::absolute(out).lexically_normal();
  const fs::path parent = abs.has_filename() ? abs.parent_path() : abs.parent_path().parent_path();
  const std::string name = (abs.has_filename() ? abs.filename() : abs.parent_path().filename()).string();
  return parent / ("." + name + ".staging-" + std::to_string(::getpid()));
}

/// Puts the finished staging folder in place of `out` (the old folder removed last).
void commit(const fs::path& staging, const fs::path& out) {
  const fs::path old = staging.parent_path() / (staging.filename().string() + ".old");
  const bool had = fs::exists(out);
  if (had) fs::rename(out, old);
  fs::rename(staging, out);
  if (had) fs::remove_all(old);
}

struct Summary {
  std::size_t frames = 0;
  std::vector<double> frame_ms;
  double total_s = 0, load_s = 0;
};

void write_summary(const fs::path& path, const Options& o, const Model& model, const Summary& r) {
  double sum = 0;
  for (double t : r.frame_ms) sum += t;
  char name_last[32];
  std::snprintf(name_last, sizeof name_last, "frame_%06zu.obj", r.frames - 1);
  std::ofstream f(path);
  f.precision(10);
  f << "{\n  \"ok\": true,\n  \"command\": \"softdeca-animate\",\n"
    << "  \"model\": {\"path\": " << quote(o.model) << ", \"K\": " << model.num_corrections()
    << ", \"vertices\": " << model.num_vertices() << ", \"faces\": " << model.num_faces()
    << ", \"correction_kernel\": \"" << kernel_name(model.correction_kernel())
    << "\", \"correction_support_vertices\": " << model.correction_support().size()
    << ", \"correction_density\": " << model.correction_density() << "},\n"
    << "  \"identity\": " << (o.rig.empty() ? std::string("\"model default (RIG)\"") : quote(o.rig)) << ",\n"
    << "  \"take\": {\"path\": " << quote(o.take) << ", \"stride\": " << o.stride << ", \"frames_limit\": "
    << (o.frames > 0 ? std::to_string(o.frames) : std::string("null")) << "},\n"
    << "  \"frames\": " << r.frames << ",\n"
    << "  \"evaluate_ms_per_frame\": {\"mean\": " << sum / double(r.frame_ms.size())
    << ", \"p95\": " << quantile(r.frame_ms, 0.95) << ", \"min\": " << *std::min_element(r.frame_ms.begin(), r.frame_ms.end())
    << ", \"max\": " << *std::max_element(r.frame_ms.begin(), r.frame_ms.end()) << ", \"threads\": 1},\n"
    << "  \"outputs\": {\"folder\": " << quote(o.out) << ", \"obj_files\": " << r.frames
    << ", \"first\": \"frame_000000.obj\", \"last\": \"" << name_last << "\"},\n"
    << "  \"timings_s\": {\"load\": " << r.load_s << ", \"total\": " << r.total_s << "}\n}\n";
  f.close();
  if (!f) throw std::runtime_error("cannot write " + path.string());
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  std::shared_ptr<const Model> model;
  std::vector<std::vector<float>> frames;
  fs::path staging;
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  Summary r;
  try {
    o = parse_args(argc, argv);
    staging = staging_for(o.out);
    model = Model::load(o.model);
    frames = read_take(o, *model);
    r.load_s = std::chrono::duration<double>(clock::now() - start).count();
  } catch (const BadInput& e) {
    if (*e.what()) std::cerr << "error: " << e.what() << "\n";
    std::cerr << "usage: softdeca-animate MODEL.sdm TAKE.csv --out DIR [--rig FILE.sdrig] [--stride n] [--frames n]"
                 " [--missing-shapes error|zero]\n";
    return 2;
  } catch (const Error& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  try {
    Context ctx(model);
    if (!o.rig.empty()) {
      try {
        ctx.set_identity_file(o.rig);
      } catch (const Error& e) {
        std::cerr << "error: " << e.what() << "\n";
        return 2;
      }
    }
    fs::remove_all(staging);
    fs::create_directories(staging);
    double eval_ms = 0.0;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const auto t0 = clock::now();
      const float* x = ctx.evaluate(frames[i]);
      r.frame_ms.push_back(std::chrono::duration<double, std::milli>(clock::now() - t0).count());
      eval_ms += r.frame_ms.back();
      char name[32];
      std::snprintf(name, sizeof name, "frame_%06zu.obj", i);
      write_obj(staging / name, *model, x);
      if ((i + 1) % 50 == 0 || i + 1 == frames.size())
        std::cout << "frame " << (i + 1) << "/" << frames.size() << "\n" << std::flush;
    }
    std::printf("%zu frames, %u vertices: evaluate %.4f ms per frame (mean, one thread)\n", frames.size(),
                model->num_vertices(), eval_ms / double(frames.size()));
    r.frames = frames.size();
    r.total_s = std::chrono::duration<double>(clock::now() - start).count();
    write_summary(staging / "summary.json", o, *model, r);
    commit(staging, o.out);
    std::printf("wrote %s (%zu OBJ frames, summary.json)\n", o.out.c_str(), frames.size());
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    std::error_code ec;
    if (!staging.empty()) fs::remove_all(staging, ec);
    return 1;
  }
  return 0;
}
