// Models from outside are vetted in a bounded child before ulna compiles them
// (src/sim/guarded_load.hpp): a crafted mesh, a huge height field, a huge model, a directory
// are clear errors in bounded time, and the test process itself never crashes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

#include "sim/guarded_load.hpp"
#include "sim/mujoco_model.hpp"

namespace {

namespace fs = std::filesystem;

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

class GuardedLoad : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("ulna_guarded_" + std::to_string(::getpid()) + "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  /// The error load_model throws for `path` (fails the test if it loads), and how long it took.
  std::string error_of(const std::string& path, double& seconds) {
    const auto t0 = std::chrono::steady_clock::now();
    std::string what;
    try {
      ulna::sim::load_model(path);
      ADD_FAILURE() << path << " loaded";
    } catch (const std::runtime_error& e) {
      what = e.what();
    }
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return what;
  }
  fs::path dir_;
};

const char* kBox =
    R"(<mujoco><worldbody><body name="b"><freejoint/><geom type="box" size=".1 .1 .1"/></body></worldbody></mujoco>)";

TEST_F(GuardedLoad, AValidModelLoadsAndIsVettedOnce) {
  const std::string p = write("box.xml", kBox);
  const auto m = ulna::sim::load_model(p);
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->ngeom, 1);
  EXPECT_NE(ulna::sim::load_model(p), nullptr);  // again: from the vetted set
}

TEST_F(GuardedLoad, ADirectoryIsNamedAsOne) {
  double s = 0;
  const std::string e = error_of(dir_.string(), s);
  EXPECT_NE(e.find("is a directory"), std::string::npos) << e;
  EXPECT_NE(e.find(dir_.string()), std::string::npos) << e;
}

TEST_F(GuardedLoad, AMissingFileIsNamed) {
  double s = 0;
  const std::string e = error_of((dir_ / "nothing.xml").string(), s);
  EXPECT_NE(e.find("not found"), std::string::npos) << e;
}

TEST_F(GuardedLoad, MuJoCosOwnErrorNamesTheFile) {
  double s = 0;
  const std::string p = write("bad.xml", "<mujoco><worldbody><geom type=\"sphere\" size=\"-1\"/></worldbody>");
  const std::string e = error_of(p, s);
  EXPECT_NE(e.find(p), std::string::npos) << e;
  EXPECT_NE(e.find("cannot load model"), std::string::npos) << e;
}

TEST_F(GuardedLoad, AMeshWhoseFaceIndexesAMissingVertexIsAnErrorNotACrash) {
  write("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999\n");
  const std::string p = write("mesh.xml", R"(<mujoco><asset><mesh name="m" file="bad.obj"/></asset>
    <worldbody><body><freejoint/><geom type="mesh" mesh="m"/></body></worldbody></mujoco>)");
  double s = 0;
  const std::string e = error_of(p, s);
  EXPECT_NE(e.find(p), std::string::npos) << e;  // MuJoCo's error, or the crash it had in the child
  EXPECT_LT(s, 30.0);
}

TEST_F(GuardedLoad, AHugeHeightFieldIsRefusedWithinTheBounds) {
  if (kSanitized) GTEST_SKIP() << "sanitizer builds have no address-space limit for the child (their shadow memory)";
  const std::string p = write("hfield.xml", R"(<mujoco><asset><hfield name="h" nrow="100000" ncol="100000" size="1 1 1 1"/>
    </asset><worldbody><geom type="hfield" hfield="h"/></worldbody></mujoco>)");
  double s = 0;
  const std::string e = error_of(p, s);
  EXPECT_NE(e.find(p), std::string::npos) << e;
  EXPECT_TRUE(e.find("memory") != std::string::npos || e.find("height-field") != std::string::npos) << e;
  EXPECT_LT(s, 30.0);
}

TEST_F(GuardedLoad, AFileOverTheSizeLimitIsRefusedBeforeMuJoCoReadsIt) {
  std::string text = "<mujoco><worldbody>\n";
  const std::string geom = "<geom type=\"sphere\" size=\"0.01\" pos=\"0 0 0\"/>\n";
  while (text.size() < (33u << 20)) text += geom;
  text += "</worldbody></mujoco>\n";
  const std::string p = write("huge.xml", text);
  double s = 0;
  const std::string e = error_of(p, s);
  EXPECT_NE(e.find("larger than the 32 MiB"), std::string::npos) << e;
  EXPECT_LT(s, 30.0);
}

TEST_F(GuardedLoad, CountsOverTheLimitsAreRefused) {
  ulna::sim::ModelLimits limits;
  limits.max_geoms = 50;
  std::string text = "<mujoco><worldbody>\n";
  for (int i = 0; i < 60; ++i) text += "<geom type=\"sphere\" size=\"0.01\"/>\n";
  text += "</worldbody></mujoco>\n";
  const std::string p = write("many.xml", text);
  try {
    ulna::sim::vet_model_file(p, limits);
    ADD_FAILURE() << "60 geoms passed a limit of 50";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("geoms 60 (at most 50)"), std::string::npos) << e.what();
  }
}

TEST_F(GuardedLoad, ACompileOverTheDeadlineIsStopped) {
  if (kSanitized) GTEST_SKIP() << "the deadline is the same code; under a sanitizer the compile's speed is not the point";
  ulna::sim::ModelLimits limits;
  limits.max_seconds = 0.05;  // far below what 20 000 geoms take to compile
  limits.max_geoms = 1000000;
  std::string text = "<mujoco><worldbody>\n";
  for (int i = 0; i < 20000; ++i) text += "<body><freejoint/><geom type=\"sphere\" size=\"0.01\"/></body>\n";
  text += "</worldbody></mujoco>\n";
  const std::string p = write("slow.xml", text);
  try {
    ulna::sim::vet_model_file(p, limits);
    ADD_FAILURE() << "compiled within 50 ms";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("did not compile it within"), std::string::npos) << e.what();
  }
}

TEST_F(GuardedLoad, MuJoCosWarningsGoToStderrNotToALogFileInTheWorkingDirectory) {
  const fs::path cwd = fs::current_path();
  fs::current_path(dir_);
  ulna::sim::install_mujoco_message_handlers();
  mju_warning("a run-time warning, as mj_step gives them");
  EXPECT_FALSE(fs::exists(dir_ / "MUJOCO_LOG.TXT"));
  fs::current_path(cwd);
}

}  // namespace
