#pragma once
// The viewable + machine-readable files of one model folder, shared by `softdeca template` and
// `softdeca fit`: model.h5, skin.obj, eyes.obj, skull.obj (groups cranium, mandible,
// upper_teeth, lower_teeth, spine), muscles.obj (one group per muscle), skin_wrap.obj,
// muscle_wrap.obj, skull_wrap.obj, tets.vtu (region, muscle, layer, volume, quality, fibre;
// node_class) and skin.glb (the skin with its 52 ARKit morph targets, metres).
#include <filesystem>
#include <string>

#include "lhm/head_model.hpp"

namespace softdeca::lhm {

/// Write every file above into `dir` (an existing folder, usually a StagedOutput staging folder).
void write_model_folder(const HeadModel& model, const std::filesystem::path& dir);

/// Save `model` as DIR/model.h5 by write-then-rename (DIR created if missing), for caches that
/// are rewritten in place (the head scene's template cache): the file is written into a hidden
/// staging folder inside DIR, then renamed over DIR/model.h5. A reader never sees a half-written
/// model, a writer killed midway leaves the previous one (and a `.staging-*` folder), and of
/// concurrent writers the last rename wins, each leaving a complete file. Other files in DIR
/// (e.g. activation.h5, keyed by the model's hash) are kept. A non-empty `template_key`
/// (lhm/template_key.hpp) is stored on the file before the rename.
void replace_model(const HeadModel& model, const std::filesystem::path& dir, const std::string& template_key = "");

}  // namespace softdeca::lhm
