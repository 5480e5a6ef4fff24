// StagedOutput: a committed run replaces its --out folder whole (no stale file of an earlier run
// survives), an uncommitted one leaves the old folder byte-identical, and no hidden staging or
// old folder is left beside it.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/summary.hpp"

using namespace softdeca;
namespace fs = std::filesystem;

namespace {

struct Staged : ::testing::Test {
  fs::path root = fs::temp_directory_path() / ("softdeca_staged_" + std::to_string(::getpid()));
  fs::path out = root / "out";
  void SetUp() override {
    fs::remove_all(root);
    fs::create_directories(root);
  }
  void TearDown() override { fs::remove_all(root); }

  static void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }
  /// Every file under `dir` (relative name -> contents).
  static std::map<std::string, std::string> contents(const fs::path& dir) {
    std::map<std::string, std::string> m;
    for (const auto& e : fs::recursive_directory_iterator(dir))
      if (e.is_regular_file()) {
        std::ifstream in(e.path(), std::ios::binary);
        std::ostringstream s;
        s << in.rdbuf();
        m[fs::relative(e.path(), dir).string()] = s.str();
      }
    return m;
  }
  /// Names in `root` (the hidden staging / old folders would show up here).
  std::vector<std::string> siblings() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(root)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
  /// One run writing `files` (name -> text) and committing.
  void run(const std::map<std::string, std::string>& files) {
    StagedOutput s(out);
    for (const auto& [name, text] : files) write(s.path(name), text);
    s.commit();
  }
};

}  // namespace

TEST_F(Staged, FirstRunCreatesTheFolder) {
  run({{"summary.json", "{}"}, {"skin_a.obj", "a"}});
  EXPECT_EQ(contents(out), (std::map<std::string, std::string>{{"summary.json", "{}"}, {"skin_a.obj", "a"}}));
  EXPECT_EQ(siblings(), std::vector<std::string>{"out"});
}

TEST_F(Staged, RerunWithFewerFilesLeavesNoStaleFile) {
  run({{"summary.json", "1"}, {"skin_a.obj", "a1"}, {"skin_b.obj", "b1"}});
  fs::create_directories(out / "sub");
  write(out / "sub" / "x.txt", "not written by the second run");
  run({{"summary.json", "2"}, {"skin_a.obj", "a2"}});
  EXPECT_EQ(contents(out), (std::map<std::string, std::string>{{"summary.json", "2"}, {"skin_a.obj", "a2"}}));
  EXPECT_EQ(siblings(), std::vector<std::string>{"out"});
}

TEST_F(Staged, UncommittedRunLeavesTheOldFolderByteIdentical) {
  run({{"summary.json", "old"}, {"skin_a.obj", "a"}, {"skin_b.obj", "b"}});
  const auto before = contents(out);
  {
    StagedOutput s(out);
    write(s.path("summary.json"), "new");
    write(s.path("skin_c.obj"), "c");
  }  // no commit: a failure before the end
  EXPECT_EQ(contents(out), before);
  EXPECT_EQ(siblings(), std::vector<std::string>{"out"});
}

TEST_F(Staged, EmptyFolderIsReplaced) {
  fs::create_directories(out);
  run({{"summary.json", "{}"}});
  EXPECT_EQ(contents(out).size(), 1u);
}

TEST_F(Staged, RefusesAFolderThatIsNotAnOutput) {
  fs::create_directories(out);
  write(out / "thesis.tex", "precious");
  EXPECT_THROW(StagedOutput s(out), InputError);
  EXPECT_EQ(contents(out), (std::map<std::string, std::string>{{"thesis.tex", "precious"}}));
  EXPECT_EQ(siblings(), std::vector<std::string>{"out"});
}

TEST_F(Staged, RefusesAFile) {
  write(out, "a file");
  EXPECT_THROW(StagedOutput s(out), InputError);
}

TEST_F(Staged, TrailingSlashAndDotsNameTheSameFolder) {
  run({{"summary.json", "1"}, {"old.txt", "o"}});
  {
    StagedOutput s((root / "." / "out" / "").string());
    write(s.path("summary.json"), "2");
    s.commit();
  }
  EXPECT_EQ(contents(out), (std::map<std::string, std::string>{{"summary.json", "2"}}));
  EXPECT_EQ(siblings(), std::vector<std::string>{"out"});
}

TEST_F(Staged, SymlinkedFolderIsReplacedBehindTheLink) {
  const fs::path real = root / "real";
  fs::create_directories(real);
  write(real / "summary.json", "1");
  write(real / "stale.obj", "s");
  fs::create_directory_symlink(real, out);
  run({{"summary.json", "2"}});
  EXPECT_TRUE(fs::is_symlink(out));
  EXPECT_EQ(contents(real), (std::map<std::string, std::string>{{"summary.json", "2"}}));
  EXPECT_EQ(siblings(), (std::vector<std::string>{"out", "real"}));
}

TEST_F(Staged, FilesInFolderKeepsNeighbours) {
  fs::create_directories(out);
  write(out / "jaw.obj", "jaw");
  write(out / "summary.json", "old");
  {
    StagedOutput s(out, StagedOutput::Mode::kFilesInFolder);
    write(s.path("smile.obj"), "smile");
    write(s.path("summary.json"), "new");
    s.commit();
  }
  EXPECT_EQ(contents(out),
            (std::map<std::string, std::string>{{"jaw.obj", "jaw"}, {"smile.obj", "smile"}, {"summary.json", "new"}}));
}

TEST_F(Staged, FilesInFolderUncommittedRemovesTheFolderItCreated) {
  {
    StagedOutput s(out, StagedOutput::Mode::kFilesInFolder);
    write(s.path("smile.obj"), "smile");
  }
  EXPECT_FALSE(fs::exists(out));
  fs::create_directories(out);
  write(out / "jaw.obj", "jaw");
  {
    StagedOutput s(out, StagedOutput::Mode::kFilesInFolder);
    write(s.path("jaw.obj"), "other");
  }
  EXPECT_EQ(contents(out), (std::map<std::string, std::string>{{"jaw.obj", "jaw"}}));
}
