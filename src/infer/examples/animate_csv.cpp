// softdeca-animate MODEL.sdm TAKE.csv --out DIR [--rig FILE.sdrig] [--stride n] [--frames n]
// Animates a Live Link Face CSV take (header Timecode,BlendShapeCount,EyeBlinkLeft,...) with a
// trained model and writes one OBJ per frame (DIR/frame_NNNNNN.obj, the model's faces).
// Exit codes: 0 done, 1 a failure while running, 2 bad input (the message names the file, the
// line and the column).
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

/// The take's frames as 52 weights each (shapes without a column stay 0).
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
  for (std::size_t s = 0; s < covered.size(); ++s)
    if (!covered[s]) std::cout << "note: no column for " << model.blendshape_names()[s] << ", held at 0\n";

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

}  // namespace

int main(int argc, char** argv) {
  Options o;
  std::shared_ptr<const Model> model;
  std::vector<std::vector<float>> frames;
  try {
    o = parse_args(argc, argv);
    model = Model::load(o.model);
    frames = read_take(o, *model);
  } catch (const BadInput& e) {
    if (*e.what()) std::cerr << "error: " << e.what() << "\n";
    std::cerr << "usage: softdeca-animate MODEL.sdm TAKE.csv --out DIR [--rig FILE.sdrig] [--stride n] [--frames n]\n";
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
    fs::create_directories(o.out);
    using clock = std::chrono::steady_clock;
    double eval_ms = 0.0;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const auto t0 = clock::now();
      const float* x = ctx.evaluate(frames[i]);
      eval_ms += std::chrono::duration<double, std::milli>(clock::now() - t0).count();
      char name[32];
      std::snprintf(name, sizeof name, "frame_%06zu.obj", i);
      write_obj(fs::path(o.out) / name, *model, x);
      if ((i + 1) % 50 == 0 || i + 1 == frames.size())
        std::cout << "frame " << (i + 1) << "/" << frames.size() << "\n" << std::flush;
    }
    std::printf("%zu frames, %u vertices: evaluate %.4f ms per frame (mean, one thread)\n", frames.size(),
                model->num_vertices(), eval_ms / double(frames.size()));
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
