// softdeca-animate on the real Live Link Face take (skipped when the shared data is absent).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include "synthetic_model.hpp"

namespace fs = std::filesystem;

#ifdef SOFTDECA_ANIMATE_EXE
namespace {

int run(const std::string& args, const fs::path& log) {
  const int rc = std::system((std::string(SOFTDECA_ANIMATE_EXE) + " " + args + " > " + log.string() + " 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

TEST(InferAnimate, LiveLinkFaceTakeToObjFrames) {
  const fs::path csv = fs::path(SOFTDECA_INFER_SOURCE_DIR) / "../../../shared/data/external/MySlate_3_Jason_Millers_iPhone.csv";
  if (!fs::exists(csv)) GTEST_SKIP() << "absent: " << csv;
  const fs::path dir = fs::temp_directory_path() / ("softdeca_infer_animate_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  softdeca::infer::testing::synthetic_model(softdeca::infer::testing::SyntheticSpec{}).write((dir / "m.sdm").string());

  ASSERT_EQ(run((dir / "m.sdm").string() + " " + csv.string() + " --out " + (dir / "obj").string() +
                    " --stride 100 --frames 3", dir / "log"), 0) << slurp(dir / "log");
  const std::string log = slurp(dir / "log");
  EXPECT_NE(log.find("9 head/eye rotation columns ignored"), std::string::npos) << log;
  EXPECT_NE(log.find("3 frames, 500 vertices: evaluate"), std::string::npos) << log;
  EXPECT_TRUE(fs::exists(dir / "obj/frame_000002.obj"));
  EXPECT_FALSE(fs::exists(dir / "obj/frame_000003.obj"));
  const std::string obj = slurp(dir / "obj/frame_000000.obj");
  EXPECT_EQ(std::count(obj.begin(), obj.end(), 'v'), 500);
  EXPECT_EQ(std::count(obj.begin(), obj.end(), 'f'), 500);
  const std::string summary = slurp(dir / "obj/summary.json");
  EXPECT_NE(summary.find("\"ok\": true"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"frames\": 3,"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"vertices\": 500"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"evaluate_ms_per_frame\": {\"mean\": "), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"last\": \"frame_000002.obj\""), std::string::npos) << summary;
  for (const auto& e : fs::directory_iterator(dir))  // no staging folder left behind
    EXPECT_EQ(e.path().filename().string().find(".obj.staging"), std::string::npos) << e.path();

  // a second run replaces the folder as a whole (a longer take's frames do not linger)
  ASSERT_EQ(run((dir / "m.sdm").string() + " " + csv.string() + " --out " + (dir / "obj").string() +
                    " --stride 100 --frames 2", dir / "log"), 0) << slurp(dir / "log");
  EXPECT_TRUE(fs::exists(dir / "obj/frame_000001.obj"));
  EXPECT_FALSE(fs::exists(dir / "obj/frame_000002.obj"));
  EXPECT_NE(slurp(dir / "obj/summary.json").find("\"frames\": 2,"), std::string::npos);
  // a folder that is no earlier output is not replaced
  fs::create_directories(dir / "mine");
  std::ofstream(dir / "mine/keep.txt") << "x";
  EXPECT_EQ(run((dir / "m.sdm").string() + " " + csv.string() + " --out " + (dir / "mine").string(), dir / "log3"), 2);
  EXPECT_TRUE(fs::exists(dir / "mine/keep.txt"));

  // a weight out of 0..1 is bad input naming line and column
  std::string take = slurp(csv);
  const auto second_line = take.find('\n') + 1;
  const auto third_cell = take.find(',', take.find(',', second_line) + 1) + 1;
  take.replace(third_cell, take.find(',', third_cell) - third_cell, "1.5");
  std::ofstream(dir / "bad.csv") << take;
  EXPECT_EQ(run((dir / "m.sdm").string() + " " + (dir / "bad.csv").string() + " --out " + (dir / "bad").string(),
                dir / "log2"), 2);
  EXPECT_NE(slurp(dir / "log2").find("line 2, column 3 (EyeBlinkLeft): weight 1.5 (expected 0..1)"), std::string::npos)
      << slurp(dir / "log2");
  EXPECT_FALSE(fs::exists(dir / "bad"));

  // a take without the JawOpen column (the first 4 rows): bad input naming it, held at 0 with
  // --missing-shapes zero
  {
    std::ifstream in(csv);
    std::ofstream out(dir / "few.csv");
    std::string line;
    long drop = -1;
    for (int row = 0; row < 5 && std::getline(in, line); ++row) {
      std::vector<std::string> cells;
      std::stringstream ss(line);
      for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
      if (row == 0) drop = std::find(cells.begin(), cells.end(), "JawOpen") - cells.begin();
      ASSERT_LT(drop, static_cast<long>(cells.size()));
      cells.erase(cells.begin() + drop);
      for (std::size_t c = 0; c < cells.size(); ++c) out << (c ? "," : "") << cells[c];
      out << "\n";
    }
  }
  EXPECT_EQ(run((dir / "m.sdm").string() + " " + (dir / "few.csv").string() + " --out " + (dir / "few").string(),
                dir / "log4"), 2);
  EXPECT_NE(slurp(dir / "log4").find("few.csv: line 1: no column for 1 of the model's 52 shapes: jawOpen (--missing-shapes zero"),
            std::string::npos) << slurp(dir / "log4");
  EXPECT_FALSE(fs::exists(dir / "few"));
  EXPECT_EQ(run((dir / "m.sdm").string() + " " + (dir / "few.csv").string() + " --out " + (dir / "few").string() +
                    " --missing-shapes zero", dir / "log5"), 0) << slurp(dir / "log5");
  EXPECT_NE(slurp(dir / "log5").find("note: no column for jawOpen, held at 0"), std::string::npos) << slurp(dir / "log5");
  EXPECT_TRUE(fs::exists(dir / "few/frame_000003.obj"));
  EXPECT_EQ(run((dir / "m.sdm").string() + " " + (dir / "few.csv").string() + " --out " + (dir / "few2").string() +
                    " --missing-shapes hold", dir / "log6"), 2);
  EXPECT_NE(slurp(dir / "log6").find("--missing-shapes: 'hold' (expected error or zero)"), std::string::npos) << slurp(dir / "log6");
  fs::remove_all(dir);
}
#endif
