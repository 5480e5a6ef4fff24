#pragma once
// Shared by the results-file tests: the tiny spec's samples, a 4-vertex tetrahedron skin as the
// layout, and a private temporary folder (created fresh, removed after each test).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "sweep/results.hpp"

namespace softdeca::sweep::testing {

inline const std::filesystem::path kTinySpec =
    std::filesystem::path(SOFTDECA_SOURCE_DIR) / "inputs" / "sweeps" / "tiny.toml";

struct TinyResults : ::testing::Test {
  std::filesystem::path dir = std::filesystem::temp_directory_path() /
                              ("softdeca_results_" + std::to_string(::getpid()));
  SweepSpec spec = parse_spec(kTinySpec);
  std::vector<Sample> samples = expand_samples(spec);
  ResultsLayout layout;
  void SetUp() override {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    layout.num_vertices = 4;
    layout.faces.resize(4, 3);
    layout.faces << 0, 1, 2, 0, 2, 3, 0, 3, 1, 1, 3, 2;
    for (int i = 0; i < 52; ++i) layout.blendshape_names.push_back("s" + std::to_string(i));
    layout.evaluator = "unit-test";
  }
  void TearDown() override { std::filesystem::remove_all(dir); }
  std::string path(const std::string& name) const { return (dir / name).string(); }
};

}  // namespace softdeca::sweep::testing
