#pragma once
// Live Link Face CSV takes (Epic's iPhone app, and tools that write its format): a header
// `Timecode,BlendShapeCount,<shape columns>,[HeadYaw,...,RightEyeRoll]`, then one row per captured
// frame. Columns are matched by name (the app's order is not ARKit's: JawForward, JawRight,
// JawLeft, JawOpen ...; names in any spelling arkit_index accepts), head and eye rotation columns
// are ignored with a note (a blendshape rig has no head or eye pose).
//
// Frame rate: the timecode is HH:MM:SS:FF.mmm on the device's timecode base, which the file does
// not state; the rate of the take is therefore measured, as the median number of rows per
// complete second of the timecode (a 60 fps take: 60; alex_rom_3: 30 rows per second on a
// 60 fps timecode). Takes shorter than two seconds need an explicit rate.
#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace softdeca::lhm {

struct LiveLinkOptions {
  int start = 0;        ///< first row used (0 = the first data row)
  int frames = 0;       ///< at most this many frames (0: all)
  int stride = 1;       ///< every stride-th row from `start`
  bool require_all_shapes = false;  ///< a take without a column for one of the 52 shapes is an error
                                    ///< naming all missing ones (else they are held at 0, with a note)
  std::string zero_option = "missing_shapes = \"zero\"";  ///< what the message names as the opt-out
};

struct LiveLinkTake {
  std::vector<std::array<double, 52>> weights;  ///< one per frame used
  std::vector<int> rows;                        ///< the data row (0-based) of each frame
  std::vector<int> lines;                       ///< its line in the file (1-based)
  double rows_per_second = 0;                   ///< measured from the timecodes (0: take too short)
  std::vector<std::string> notes;               ///< ignored columns, shapes without a column
};

/// Reads a take. InputError(file, "line L, column C (Name)", ...) for a cell that is not a number
/// or outside 0..1 (ARKit overshoots a little: values in [-0.05, 1.05] are clamped, and counted in
/// the notes), a row with
/// another cell count than the header, an unknown column name, a missing shape column when
/// `require_all_shapes`, options out of range, or no frame left.
LiveLinkTake read_live_link_take(const std::filesystem::path& path, const LiveLinkOptions& options = {});

}  // namespace softdeca::lhm
