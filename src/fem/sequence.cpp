// The [sequence] table of head scenes (see sequence.hpp).
#include "fem/sequence.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <optional>

#include "core/error.hpp"
#include "fem/head_solver.hpp"
#include "fem/parameters.hpp"
#include "fem/scene.hpp"
#include "lhm/live_link.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::fem {

std::array<double, 52> parse_frame_weights(const toml::node& n, const std::string& file, const std::string& field) {
  if (n.is_string()) return lhm::parse_weights(n.value<std::string>().value(), file, field);
  if (!n.is_table()) throw InputError(file, field, "expected a string \"name=value, ...\" or a table {name = value}");
  std::string text;
  for (const auto& [k, v] : *n.as_table()) {
    if (!(v.is_integer() || v.is_floating_point()))
      throw InputError(file, field + "." + std::string(k.str()), "expected a number in 0..1");
    char buf[64];
    std::snprintf(buf, sizeof buf, "=%.17g", v.value<double>().value());
    text += (text.empty() ? "" : ",") + std::string(k.str()) + buf;
  }
  return lhm::parse_weights(text, file, field);
}

namespace {

double read_param(const toml::table& t, const char* key, double fallback, const std::string& file,
                  const std::string& field) {
  return param_at(t, scene_parameter("sequence", key), fallback, file, field + "." + key);
}

/// Frames at k / fps from the first key's time to the last, weights linear between keys.
SequenceFrames frames_from_keys(const toml::array& keys, double fps, const std::string& file,
                                const std::string& where) {
  std::vector<double> key_times;
  std::vector<std::array<double, 52>> key_weights;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const std::string field = where + ".keys[" + std::to_string(i) + "]";
    const toml::table* k = keys[i].as_table();
    if (!k) throw InputError(file, field, "expected a table {time, weights}");
    check_keys(*k, {"time", "weights"}, file, field + ".");
    const auto t = (*k)["time"].value<double>();
    if (!t || !std::isfinite(*t) || *t < 0) throw InputError(file, field + ".time", "expected a time >= 0 s");
    if (!key_times.empty() && !(*t > key_times.back()))
      throw InputError(file, field + ".time", "got " + format_number(*t) + " (expected times increasing from key to key)");
    const toml::node* w = k->get("weights");
    if (!w) throw InputError(file, field + ".weights", "missing");
    key_times.push_back(*t);
    key_weights.push_back(parse_frame_weights(*w, file, field + ".weights"));
  }
  SequenceFrames out;
  out.fps = fps;
  out.source = "keys";
  const double t0 = key_times.front(), span = key_times.back() - t0;
  const long n = static_cast<long>(std::floor(span * fps + 1e-9)) + 1;
  std::size_t seg = 0;
  for (long f = 0; f < n; ++f) {
    const double t = t0 + f / fps;
    while (seg + 1 < key_times.size() - 1 && t > key_times[seg + 1]) ++seg;
    std::array<double, 52> w = key_weights[seg];
    if (key_times.size() > 1) {
      const double a = std::clamp((t - key_times[seg]) / (key_times[seg + 1] - key_times[seg]), 0.0, 1.0);
      for (int s = 0; s < 52; ++s) w[s] = (1 - a) * key_weights[seg][s] + a * key_weights[seg + 1][s];
    }
    out.weights.push_back(w);
    out.times.push_back(t - t0);
  }
  return out;
}

}  // namespace

SequenceFrames parse_sequence(const toml::table& t, const std::filesystem::path& scene_file, const std::string& where) {
  const std::string file = scene_file.string();
  const std::string w = where + ".";
  check_keys(t, {"file", "fps", "start", "frames", "stride", "keys", "missing_shapes"}, file, w);
  const bool has_file = t.contains("file"), has_keys = t.contains("keys");
  if (has_file == has_keys)
    throw InputError(file, where, "give either file = \"take.csv\" (Live Link Face) or keys = [...], exactly one");
  if (has_keys) {
    const toml::array* keys = t["keys"].as_array();
    if (!keys || keys->empty()) throw InputError(file, w + "keys", "expected a non-empty array of {time, weights}");
    if (!t.contains("fps")) throw InputError(file, w + "fps", "missing (expected the frame rate of the keyed sequence)");
    for (const char* k : {"start", "frames", "stride", "missing_shapes"})
      if (t.contains(k)) throw InputError(file, w + k, "applies only to a take (" + w + "file)");
    return frames_from_keys(*keys, read_param(t, "fps", 30, file, where), file, where);
  }
  std::filesystem::path take = get_string_or(t, "file", "", file, w + "file");
  if (take.is_relative()) take = scene_file.parent_path() / take;
  if (!std::filesystem::exists(take))
    throw InputError(file, w + "file", "'" + take.string() + "' does not exist (expected a Live Link Face CSV)");
  lhm::LiveLinkOptions o;
  o.start = static_cast<int>(read_param(t, "start", o.start, file, where));
  o.frames = static_cast<int>(read_param(t, "frames", o.frames, file, where));
  o.stride = static_cast<int>(read_param(t, "stride", o.stride, file, where));
  // A take without a column for some shape is bad input unless the scene says to hold them at 0.
  const std::string missing = get_string_or(t, "missing_shapes", "error", file, w + "missing_shapes");
  if (missing != "error" && missing != "zero")
    throw InputError(file, w + "missing_shapes", "got '" + missing + "' (expected \"error\" or \"zero\")");
  o.require_all_shapes = missing == "error";
  lhm::LiveLinkTake tk;
  try {
    tk = lhm::read_live_link_take(take, o);
  } catch (const InputError& e) {  // a start past the take's end is the scene's field, not the take's
    if (e.field() != "start") throw;
    throw InputError(file, w + "start", take.filename().string() + ": " +
                                            std::string(e.what()).substr(e.file().size() + e.field().size() + 4));
  }
  SequenceFrames out;
  out.source = take.string();
  out.notes = tk.notes;
  out.fps = t.contains("fps") ? read_param(t, "fps", 30, file, where) : tk.rows_per_second;
  if (!(out.fps > 0))
    throw InputError(file, w + "fps", "the take is too short to measure its rate from the timecodes (expected fps = ...)");
  out.weights = tk.weights;
  for (int r : tk.rows) out.times.push_back((r - tk.rows.front()) / out.fps);
  return out;
}

SampleResult solve_sequence_frame(HeadSolver& solver, const HeadMaterials& materials,
                                  const std::array<double, 52>& weights, const std::array<double, 52>* previous_weights,
                                  int substeps, const SolveControls& controls, const RowMatX3d* previous) {
  if (substeps <= 1 || !previous_weights) return solver.solve(materials, weights, controls, previous);
  const std::array<double, 52>& w0 = *previous_weights;
  SolveStats sum;
  int invalid_steps = 0;  // intermediate steps without a valid state
  std::optional<RowMatX3d> start;
  if (previous) start = *previous;
  SampleResult r;
  for (int k = 1; k <= substeps; ++k) {
    std::array<double, 52> w = weights;
    const double a = static_cast<double>(k) / substeps;  // weights linear between the frames
    for (int i = 0; i < 52; ++i) w[i] = (1.0 - a) * w0[i] + a * weights[i];
    r = solver.solve(materials, w, controls, start ? &*start : nullptr);
    sum.newton_iterations += r.stats.newton_iterations;
    sum.load_steps += r.stats.load_steps;
    sum.cutbacks += r.stats.cutbacks;
    sum.seconds += r.stats.seconds;
    sum.assembly_seconds += r.stats.assembly_seconds;
    sum.linear_solve_seconds += r.stats.linear_solve_seconds;
    if (!r.stats.valid && k < substeps) ++invalid_steps;
    if (controls.start == SolveStart::kPrevious) {
      if (r.stats.valid) start = solver.node_positions();
      else start.reset();
    }
  }
  // The last step's state and reasons; the work of all of them.
  r.stats.newton_iterations = sum.newton_iterations;
  r.stats.load_steps = sum.load_steps;
  r.stats.cutbacks = sum.cutbacks;
  r.stats.seconds = sum.seconds;
  r.stats.assembly_seconds = sum.assembly_seconds;
  r.stats.linear_solve_seconds = sum.linear_solve_seconds;
  if (invalid_steps > 0)
    r.stats.start_note += std::string(r.stats.start_note.empty() ? "" : "; ") + std::to_string(invalid_steps) +
                          " of " + std::to_string(substeps) + " substeps not valid (inertia restarted from them)";
  return r;
}

}  // namespace softdeca::fem
