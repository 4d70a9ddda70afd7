// The `ulna` command line, run as a user would: JSON Lines through `ulna fk | ulna ik`.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <sys/wait.h>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

using nlohmann::json;

struct CliRun {
  int status;
  std::vector<json> lines;
};

CliRun run(const std::string& args, const std::string& input) {
  static int counter = 0;
  const std::string in_path =
      testing::TempDir() + "ulna_cli_in_" + std::to_string(getpid()) + "_" + std::to_string(counter++) + ".jsonl";
  std::ofstream(in_path) << input;
  const std::string cmd = std::string(ULNA_CLI) + " " + args + " < " + in_path + " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  CliRun r{};
  std::string text;
  char buf[4096];
  while (fgets(buf, sizeof buf, p)) text += buf;
  r.status = pclose(p);
  std::remove(in_path.c_str());
  std::istringstream ss(text);
  for (std::string line; std::getline(ss, line);) r.lines.push_back(json::parse(line));
  return r;
}

TEST(Cli, FkThenIkRoundTrips) {
  const std::vector<double> q{-0.6, 0.25, -0.4, -1.3, 0.7};
  for (const char* side : {"right", "left"}) {
    const std::string arm = std::string("--upper-arm 0.32 --forearm 0.24 --side ") + side;
    const CliRun fk = run("fk " + arm, json{{"q", q}}.dump() + "\n");
    ASSERT_EQ(fk.status, 0);
    ASSERT_EQ(fk.lines.size(), 1u);
    const CliRun ik = run("ik " + arm, fk.lines[0].dump() + "\n");
    ASSERT_EQ(ik.status, 0);
    ASSERT_EQ(ik.lines.size(), 1u);
    EXPECT_EQ(ik.lines[0]["status"], "ok");
    for (int i = 0; i < 5; ++i) EXPECT_NEAR(ik.lines[0]["q"][i].get<double>(), q[i], 1e-12);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(ik.lines[0]["elbow"][i].get<double>(), fk.lines[0]["elbow"][i].get<double>(), 1e-12);
    }
    EXPECT_LE(std::abs(ik.lines[0]["residual"].get<double>()), 1e-12);
  }
}

TEST(Cli, BadLinesAreReportedAndProcessingContinues) {
  const std::string input =
      "{\"t\": 0.0, \"p\": [0.25, 0, -0.3], \"R\": [[0,0,-1],[0,1,0],[1,0,0]]}\n"
      "not json\n"
      "{\"p\": [0, 0, -0.55], \"quat\": [0, 0, 0, 0]}\n"
      "{\"t\": 0.2, \"p\": [0, 0, -0.55], \"quat\": [1, 0, 0, 0]}\n";
  const CliRun r = run("ik", input);
  EXPECT_NE(r.status, 0);
  ASSERT_EQ(r.lines.size(), 4u);
  EXPECT_EQ(r.lines[0]["status"], "ok");
  EXPECT_DOUBLE_EQ(r.lines[0]["t"].get<double>(), 0.0);
  EXPECT_EQ(r.lines[1]["line"], 2);
  EXPECT_EQ(r.lines[1]["status"], "error");
  EXPECT_EQ(r.lines[1]["error"].get<std::string>().rfind("malformed JSON at column 2: ", 0), 0u) << r.lines[1]["error"];
  EXPECT_EQ(r.lines[2]["error"], "\"quat\" is the zero quaternion");
  EXPECT_EQ(r.lines[3]["status"], "singular");  // straight arm hanging down
  EXPECT_DOUBLE_EQ(r.lines[3]["t"].get<double>(), 0.2);
}

TEST(Cli, InconsistentInputReportsTheResidual) {
  // A straight arm 5 cm too long.
  const CliRun r = run("ik", "{\"p\": [0, 0, -0.60], \"quat\": [1, 0, 0, 0]}\n");
  EXPECT_EQ(r.status, 0);
  ASSERT_EQ(r.lines.size(), 1u);
  EXPECT_EQ(r.lines[0]["status"], "inconsistent");
  EXPECT_NEAR(r.lines[0]["residual"].get<double>(), 0.05, 1e-12);
}

TEST(Cli, HumanLimitsClampAndNameTheJoint) {
  const CliRun fk = run("fk", R"({"q": [-0.5, 0.2, 0.3, -3.0, 0.1]})"
                              "\n");
  const CliRun ik = run("ik --limits human", fk.lines.at(0).dump() + "\n");
  ASSERT_EQ(ik.lines.size(), 1u);
  EXPECT_EQ(ik.lines[0]["status"], "clamped");
  EXPECT_EQ(ik.lines[0]["clamped"][0], "right_elbow");
}

TEST(Cli, BenchIkJsonHasTheDocumentedKeys) {
  const CliRun r = run("bench ik --json --solves 20000 --kdl-solves 20", "");
  ASSERT_EQ(r.status, 0);
  ASSERT_EQ(r.lines.size(), 1u);
  for (const char* k : {"ulna_ns_median", "ulna_ns_p99", "kdl_lma_ns_median", "kdl_lma_success", "kdl_nrjl_ns_median",
                        "kdl_nrjl_success", "ratio_lma"}) {
    EXPECT_TRUE(r.lines[0].contains(k)) << k;
  }
  EXPECT_EQ(r.lines[0]["ulna_success"].get<double>(), 1.0);
}

/// What the dynamic linker loads for `program` (ldd's lines).
std::string linked_libraries(const std::string& program) {
  FILE* p = popen(("ldd " + program + " 2>&1").c_str(), "r");
  std::string text;
  char buf[4096];
  while (p && fgets(buf, sizeof buf, p)) text += buf;
  if (p) pclose(p);
  return text;
}

TEST(Cli, UlnaLinksNoBenchmarkPeerAndItsBenchmarksAreOneProgram) {
  // `ulna bench` runs ulna-bench beside it; ulna itself loads neither KDL nor FCL nor Google
  // Benchmark (the peers the benchmarks measure against)
  const std::string ulna = linked_libraries(ULNA_CLI);
  ASSERT_NE(ulna.find("libc.so"), std::string::npos) << "ldd read the program: " << ulna;
  for (const char* peer : {"liborocos-kdl", "libfcl", "libbenchmark"}) {
    EXPECT_EQ(ulna.find(peer), std::string::npos) << "ulna loads " << peer;
  }
#ifdef ULNA_HAVE_KDL
  EXPECT_NE(linked_libraries(ULNA_BENCH_CLI).find("liborocos-kdl"), std::string::npos) << "ulna-bench measures against KDL";
#endif
  // the same program, the same answer, either way it is started
  const std::string direct = std::string(ULNA_BENCH_CLI) + " ik --json --solves 1000 --kdl-solves 10 > /dev/null 2>&1";
  EXPECT_EQ(std::system(direct.c_str()), 0);
  const CliRun via_ulna = run("bench ik --json --solves 1000 --kdl-solves 10", "");
  EXPECT_EQ(via_ulna.status, 0);
  ASSERT_EQ(via_ulna.lines.size(), 1u);
  EXPECT_TRUE(via_ulna.lines[0].contains("ulna_ns_median"));
}

TEST(Cli, BundledSamplePosesSolve) {
  std::ifstream f(std::string(ULNA_SOURCE_DIR) + "/data/samples/reach_right.jsonl");
  ASSERT_TRUE(f.good());
  std::stringstream ss;
  ss << f.rdbuf();
  const CliRun r = run("ik", ss.str());
  EXPECT_EQ(r.status, 0);
  EXPECT_GT(r.lines.size(), 100u);
  for (const auto& l : r.lines) EXPECT_NE(l["status"], "error");
}

}  // namespace

#ifdef ULNA_HAVE_SIM
namespace {

TEST(CliSim, SimHoldsAndReportsTheRealTimeFactor) {
  const CliRun r = run("sim --model " + std::string(ULNA_SOURCE_DIR) + "/models/scene.xml --duration 0.5", "");
  ASSERT_EQ(r.status, 0);
  ASSERT_EQ(r.lines.size(), 1u);
  EXPECT_GT(r.lines[0]["realtime_factor"].get<double>(), 0.0);
  EXPECT_NEAR(r.lines[0]["duration_s"].get<double>(), 0.5, 1e-9);
  EXPECT_LE(r.lines[0]["max_joint_deviation_rad"].get<double>(), 1e-3);
}

TEST(CliSim, SnapshotWritesTheStereoImages) {
  const std::string dir = testing::TempDir() + "ulna_snapshot_" + std::to_string(getpid());
  const CliRun r = run("snapshot --joints '{\"right_elbow\": -1.5, \"left_elbow\": -1.0}' --out " + dir, "");
  ASSERT_EQ(r.status, 0);
  for (const char* f : {"left.png", "right.png", "stereo.png", "anaglyph.png"}) {
    std::ifstream png(dir + "/" + f, std::ios::binary);
    ASSERT_TRUE(png.good()) << f;
    char sig[8];
    png.read(sig, 8);
    EXPECT_EQ(std::string(sig + 1, 3), "PNG") << f;
  }
  EXPECT_NE(run("snapshot --joints '{\"no_such_joint\": 1}' --out " + dir, "").status, 0);
}

TEST(CliSim, BenchSimJsonHasTheDocumentedKeys) {
  const CliRun r = run("bench sim --json --duration 0.5 --frames 5", "");
  ASSERT_EQ(r.status, 0);
  ASSERT_EQ(r.lines.size(), 1u);
  EXPECT_GT(r.lines[0]["realtime_factor"].get<double>(), 0.0);
  EXPECT_GT(r.lines[0]["stereo_fps"].get<double>(), 0.0);
}

}  // namespace
#endif

#ifdef ULNA_HAVE_SIM
namespace {

TEST(CliGeometry, MassHasTheDocumentedShape) {
  const CliRun r = run("mass --model " + std::string(ULNA_SOURCE_DIR) + "/models/scene.xml",
                       "{\"joints\": {\"right_elbow\": -1.2}}\nnot json\n");
  EXPECT_NE(r.status, 0);  // the second line fails
  ASSERT_EQ(r.lines.size(), 2u);
  for (const char* side : {"right", "left"}) {
    const auto& a = r.lines[0][side];
    EXPECT_NEAR(a["mass"].get<double>(), 3.7, 0.02) << side;  // 2.0 + 1.2 + 0.5 kg
    EXPECT_EQ(a["M"].size(), 6u);
    EXPECT_EQ(a["M"][0].size(), 6u);
    EXPECT_EQ(a["gravity"].size(), 6u);
    EXPECT_EQ(a["inertia_com"].size(), 3u);
    EXPECT_EQ(a["joints"][3], std::string(side) + "_elbow");
  }
  EXPECT_EQ(r.lines[1]["status"], "error");
}

TEST(CliGeometry, CheckFindsCrossedForearms) {
  const std::string crossed =
      "{\"joints\": {\"right_shoulder_pitch\": -0.6, \"right_shoulder_roll\": 0.15, \"right_shoulder_yaw\": 1.4, "
      "\"right_elbow\": -1.57, \"left_shoulder_pitch\": -0.6, \"left_shoulder_roll\": 0.15, "
      "\"left_shoulder_yaw\": 1.4, \"left_elbow\": -1.57}}\n";
  const CliRun r = run("check --margin 0.02", "{\"joints\": {}}\n" + crossed + "{\"joints\": {\"nope\": 1}}\n");
  ASSERT_EQ(r.lines.size(), 3u);
  EXPECT_FALSE(r.lines[0]["colliding"].get<bool>());
  EXPECT_GT(r.lines[0]["min"]["arm_arm"].get<double>(), 0.05);
  EXPECT_TRUE(r.lines[1]["colliding"].get<bool>());
  EXPECT_LT(r.lines[1]["min"]["arm_arm"].get<double>(), 0.0);
  bool forearms = false;
  for (const auto& p : r.lines[1]["pairs"]) {
    EXPECT_LT(p["distance"].get<double>(), 0.02);
    forearms = forearms || (p["a"] == "right_forearm" && p["b"] == "left_forearm" && p["category"] == "arm_arm");
  }
  EXPECT_TRUE(forearms);
  EXPECT_EQ(r.lines[2]["error"], "unknown robot joint \"nope\"");
}

TEST(CliGeometry, BenchGeometryJsonHasTheDocumentedKeys) {
  const CliRun r = run("bench geometry --json --queries 400", "");
  ASSERT_EQ(r.status, 0);
  ASSERT_EQ(r.lines.size(), 1u);
  for (const char* k : {"query_us_median", "query_us_p99", "fcl_bruteforce_us_median", "ratio_fcl", "pairs_checked"}) {
    EXPECT_TRUE(r.lines[0].contains(k)) << k;
  }
}

}  // namespace
#endif

#ifdef ULNA_HAVE_SIM
namespace {

// The whole loop on real humanoids (docs/arm_chains.md, "The whole loop"): the operator crossing
// the forearms and clapping drives Unitree H1's and G1's arms through their chains; with
// avoidance the arms never touch, without it they do (so the scenario reaches them).
TEST(CliChain, HumanoidsCrossArmsAndClapWithoutSelfContactOnlyWithAvoidance) {
  // the two shipped humanoids, and a third-party one written from its published parameters
  for (const std::string robot : {"unitree_h1", "unitree_g1", "booster_t1"}) {
    const std::string m = std::string(ULNA_SOURCE_DIR) +
                          (robot == "booster_t1" ? "/tests/data/booster_t1_arms.xml" : "/models/" + robot + "/scene.xml");
    for (const std::string scenario : {"cross-arms", "clap"}) {
      if (robot == "booster_t1" && scenario == "clap") continue;  // its handless forearms do not meet when clapping
      for (const std::string avoidance : {"on", "off"}) {
        const std::string report = testing::TempDir() + "ulna_" + robot + "_" + scenario + "_" + avoidance + ".json";
        const std::string cmd = std::string(ULNA_CLI) + " run --headless --model " + m + " --scenario " + scenario +
                                " --avoidance " + avoidance + " --report " + report + " > /dev/null 2>&1";
        ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
        const json r = json::parse(std::ifstream(report));
        const std::string what = robot + " " + scenario + " avoidance " + avoidance;
        if (avoidance == "on") {
          EXPECT_EQ(r["self_contacts"].get<long>(), 0) << what;
        } else {
          EXPECT_GT(r["self_contacts"].get<long>(), 0) << what;
        }
        EXPECT_EQ(r["nan_commands"].get<long>(), 0) << what;
        EXPECT_EQ(r["safe_stops"].get<long>(), 0) << what;
      }
    }
  }
}

// grasp on Unitree G1: the postures solved for its own hand (the right_grasp site) and scene, the
// glove through its Dex3-1 map: the cube comes up (the scenario lifts 0.12 m and holds it from
// 7.5 s to 10 s), the three touch sensors feel it, nothing collides.
TEST(CliChain, UnitreeG1GraspsAndLiftsTheCubeWithItsOwnHand) {
  const std::string report = testing::TempDir() + "ulna_g1_grasp.json", summary = testing::TempDir() + "ulna_g1_grasp.txt";
  const std::string cmd = std::string(ULNA_CLI) + " run --headless --model " + std::string(ULNA_SOURCE_DIR) +
                          "/models/unitree_g1/scene.xml --scenario grasp --report " + report + " > /dev/null 2> " + summary;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const json r = json::parse(std::ifstream(report));
  std::stringstream said;
  said << std::ifstream(summary).rdbuf();
  EXPECT_NE(said.str().find("objects: cube lifted 0."), std::string::npos) << "the summary states the grasp's result:\n"
                                                                           << said.str();
  EXPECT_GT(r["objects"]["cube"]["max_lift_m"].get<double>(), 0.06) << "more than half the scenario's 0.12 m lift";
  EXPECT_GT(r["objects"]["cube"]["held_s"].get<double>(), 2.5) << "held through the lifted hold";
  for (const char* f : {"thumb", "index", "middle"}) EXPECT_GT(r["feedback"]["right"][f].get<double>(), 0.0) << f;
  EXPECT_EQ(r["self_contacts"].get<long>(), 0);
  EXPECT_EQ(r["nan_commands"].get<long>(), 0);
}

TEST(CliChain, AnyRobotsArmFkThenIkComesBackAndArmDescribesIt) {
  for (const std::string model : {"models/unitree_g1/scene.xml", "models/unitree_h1/scene.xml"}) {
    const std::string m = std::string(ULNA_SOURCE_DIR) + "/" + model;
    EXPECT_EQ(std::system((std::string(ULNA_CLI) + " arm --model " + m + " > /dev/null 2>&1").c_str()), 0) << model;
    const std::size_t n = model.find("g1") != std::string::npos ? 5 : 4;  // G1: through the wrist roll; H1: no roll
    std::string in;
    for (int k = 0; k < 20; ++k) {  // joints inside both robots' limits
      json q = json::array();
      for (std::size_t i = 0; i < n; ++i)
        q.push_back((i == 3 ? 0.6 : 0.0) + 0.04 * ((k * 7 + static_cast<int>(i) * 3) % 10) - 0.2);
      in += json{{"q", q}}.dump() + "\n";
    }
    const CliRun fk = run("fk --model " + m, in);
    ASSERT_EQ(fk.status, 0);
    std::string poses;
    for (const auto& l : fk.lines) poses += l.dump() + "\n";
    const CliRun ik = run("ik --model " + m, poses);
    ASSERT_EQ(ik.status, 0) << model;
    ASSERT_EQ(ik.lines.size(), fk.lines.size());
    std::string back;
    for (const auto& l : ik.lines) {
      EXPECT_EQ(l["status"], "ok") << model << " " << l.dump();
      EXPECT_LE(l["residual"].get<double>(), 1e-9);
      ASSERT_EQ(l["q"].size(), n);
      back += json{{"q", l["q"]}}.dump() + "\n";
    }
    const CliRun again = run("fk --model " + m, back);
    for (std::size_t i = 0; i < fk.lines.size(); ++i) {
      double d = 0;
      for (int k = 0; k < 3; ++k)
        d = std::max(d, std::abs(again.lines[i]["elbow"][k].get<double>() - fk.lines[i]["elbow"][k].get<double>()));
      EXPECT_LE(d, 1e-9) << model << ": the elbow comes back";
    }
    // a bad line is an error line and exit 1, the others still solved
    const CliRun bad = run("ik --model " + m,
                           "{\"p\": [0, 0, \"x\"], \"R\": [[1,0,0],[0,1,0],[0,0,1]]}\n" + poses.substr(0, poses.find('\n') + 1));
    EXPECT_NE(bad.status, 0);
    ASSERT_EQ(bad.lines.size(), 2u);
    EXPECT_EQ(bad.lines[0]["status"], "error");
    EXPECT_EQ(bad.lines[1]["status"], "ok");
  }
  // the neck a headset aims: named by `ulna arm` where there is one (Booster T1's, ulna's robot
  // with a neck), null where there is none (G1)
  for (const auto& [model, first] :
       std::vector<std::pair<std::string, std::string>>{{"tests/data/booster_t1_arms.xml", "AAHead_yaw"},
                                                        {"models/scene_neck.xml", "neck_yaw"},
                                                        {"models/unitree_g1/scene.xml", ""}}) {
    const std::string out = testing::TempDir() + "ulna_arm_neck.json";
    ASSERT_EQ(
        std::system(
            (std::string(ULNA_CLI) + " arm --model " + ULNA_SOURCE_DIR + "/" + model + " > " + out + " 2>/dev/null").c_str()),
        0)
        << model;
    const json described = json::parse(std::ifstream(out));  // one document, indented
    const json& neck = described["neck"];
    if (first.empty()) {
      EXPECT_TRUE(neck.is_null()) << model;
    } else {
      ASSERT_EQ(neck["joints"].size(), 2u) << model;
      EXPECT_EQ(neck["joints"][0]["name"], first) << model << ": the torso's side first";
    }
  }
}

TEST(CliOperator, ImportBvhRetargetAndCalibrate) {
  const std::string dir = testing::TempDir() + "ulna_bvh_" + std::to_string(getpid());
  const std::string session = dir + "_session.jsonl", op = dir + "_operator.json", cal = dir + "_calibrated.json";
  CliRun r = run(
      "import-bvh " + std::string(ULNA_SOURCE_DIR) + "/data/bvh/test_arms.bvh --out " + session + " --operator-out " + op, "");
  ASSERT_EQ(r.status, 0);
  std::ifstream in(session);
  std::stringstream ss;
  ss << in.rdbuf();
  r = run("retarget --operator " + op, ss.str());
  ASSERT_EQ(r.status, 0);
  ASSERT_EQ(r.lines.size(), 360u);  // one line per frame, both arms
  for (const auto& l : r.lines) {
    ASSERT_TRUE(l.contains("right") && l.contains("left"));
    EXPECT_EQ(l["right"]["q"].size(), 6u);
    EXPECT_NE(l["right"]["status"], "invalid");
  }
  // this short motion bends the elbows about a nearly fixed axis: calibrating from it finds
  // the shoulders but says the lengths are not determined (and exits 1). Calibration assumes
  // shoulders fixed in the chest frame, as the chest bone carries them (--chest-frame bone);
  // the anatomical frame measured in every frame lets a bending spine move them (its torso
  // samples carry them instead)
  const std::string rigid = dir + "_rigid.jsonl";
  ASSERT_EQ(
      run("import-bvh " + std::string(ULNA_SOURCE_DIR) + "/data/bvh/test_arms.bvh --chest-frame bone --out " + rigid, "").status,
      0);
  r = run("calibrate --session " + rigid + " --out " + cal, "");
  EXPECT_NE(r.status, 0);
  std::ifstream c(cal);
  const json j = json::parse(c);
  std::ifstream o(op);
  const json skeleton = json::parse(o);
  for (const char* side : {"right", "left"}) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(j[side]["shoulder"][k].get<double>(), skeleton[side]["shoulder"][k].get<double>(), 0.005) << side;
    }
    EXPECT_FALSE(j["calibration"][side]["ok"].get<bool>());
  }
  EXPECT_TRUE(j["torso_reference"].get<bool>());
  // a world-frame session without a calibration is a clear error
  const CliRun bad = run("run --headless --quiet --session " + session, "");
  EXPECT_NE(bad.status, 0);
}

}  // namespace
#endif

#ifdef ULNA_HAVE_SIM
namespace {

TEST(CliReport, AnHtmlReportOfCrossArmsShowsTheAvoidanceEpisodes) {
  const std::string base = testing::TempDir() + "ulna_report_" + std::to_string(getpid());
  CliRun r = run("run --headless --quiet --scenario cross-arms --report " + base + ".json", "");
  ASSERT_EQ(r.status, 0);
  r = run("report " + base + ".json --html " + base + ".html", "");
  ASSERT_EQ(r.status, 0);
  std::ifstream f(base + ".html");
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string html = ss.str();
  EXPECT_NE(html.find("Minimum distance per category"), std::string::npos);
  EXPECT_NE(html.find("d_stop"), std::string::npos);
  EXPECT_NE(html.find("<h3>safety</h3>"), std::string::npos) << "the summary grouped";
  if (html.find("uPlot") != std::string::npos) {  // uPlot inlined (web/node_modules/uplot at build time)
    EXPECT_NE(html.find("\"episodes\":[["), std::string::npos) << "avoidance episodes to shade";
    EXPECT_NE(html.find("distr: 3"), std::string::npos) << "the cycle time on a log scale";
    EXPECT_EQ(html.find("src="), std::string::npos) << "self-contained: nothing loaded";
  } else {
    EXPECT_NE(html.find("<svg"), std::string::npos);
    EXPECT_NE(html.find("class='episode'"), std::string::npos) << "avoidance episodes are shaded";
    EXPECT_EQ(html.find("<script"), std::string::npos) << "self-contained, no scripts";
  }
}

}  // namespace
#endif

// --- bad input and usage errors: clear messages and one exit-code convention -------------
// 0 ok, 1 a failure (bad input, a run that could not be done), 2 a usage error.
namespace {

struct Outcome {
  int code;         ///< the exit code
  std::string out;  ///< stdout
  std::string err;  ///< stderr
};

Outcome sh(const std::string& args, const std::string& input = "") {
  static int counter = 0;
  const std::string base = testing::TempDir() + "ulna_cli_sh_" + std::to_string(getpid()) + "_" + std::to_string(counter++);
  std::ofstream(base + ".in") << input;
  const std::string cmd = std::string(ULNA_CLI) + " " + args + " < " + base + ".in > " + base + ".out 2> " + base + ".err";
  const int status = std::system(cmd.c_str());
  auto slurp = [](const std::string& path) {
    std::ifstream f(path);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  };
  Outcome o{WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(base + ".out"), slurp(base + ".err")};
  for (const char* ext : {".in", ".out", ".err"}) std::remove((base + ext).c_str());
  return o;
}

std::string temp_file(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

TEST(CliErrors, UsageErrorsExitTwoBadInputExitsOne) {
  EXPECT_EQ(sh("fk --upper-arm nan").code, 2) << "nan is not a positive length";
  EXPECT_EQ(sh("fk --forearm inf").code, 2);
  EXPECT_EQ(sh("fk --side middle").code, 2);
  EXPECT_EQ(sh("no-such-command").code, 2);
  EXPECT_EQ(sh("--help").code, 0);
  const Outcome fk = sh("fk", "{\"q\": [0, 0, 0, 0, 0], \"t\": " + std::string(100000, '[') + std::string(100000, ']') + "}\n");
  EXPECT_EQ(fk.code, 1) << "a 100 000-deep t once overflowed the stack";
  EXPECT_NE(fk.out.find("nested deeper than 16 levels"), std::string::npos) << fk.out;
  const Outcome fk_t = sh("fk", "{\"q\": [0, 0, 0, 0, 0], \"t\": \"noon\"}\n");
  EXPECT_EQ(fk_t.code, 1);
  EXPECT_NE(fk_t.out.find("\\\"t\\\" must be a number"), std::string::npos) << fk_t.out;
  const Outcome ik = sh("ik", "{\"p\": [1e200, 0, 0], \"quat\": [1, 0, 0, 0]}\n");
  EXPECT_EQ(ik.code, 1) << "once nulls with exit 0";
  EXPECT_EQ(ik.out.find("null"), std::string::npos) << ik.out;
  EXPECT_NE(ik.out.find("\"status\":\"error\""), std::string::npos) << ik.out;
}

TEST(CliErrors, GloveValuesMustMatchTheLayout) {
  const std::string dir = testing::TempDir();
  ASSERT_EQ(sh("glove synth --layout cyberglove-22 --out " + dir + "ulna_calib.jsonl").code, 0);
  ASSERT_EQ(sh("glove calibrate --session " + dir + "ulna_calib.jsonl --out " + dir + "ulna_glove.json").code, 0);
  auto raw = [](int n) {  // {"glove_raw": [1, 1, ...]} with n values
    std::string s = "{\"glove_raw\": [";
    for (int i = 0; i < n; ++i) s += i ? ", 1" : "1";
    return s + "]";
  };
  const std::string lines = raw(0) + "}\n" + raw(1) + "}\n" + raw(25) + "}\n" + raw(22) + ", \"t\": 0.5}\n";
  const Outcome map = sh("glove map --config " + dir + "ulna_glove.json", lines);
  EXPECT_EQ(map.code, 1);
  std::istringstream out(map.out);
  std::vector<json> rows;
  for (std::string l; std::getline(out, l);) rows.push_back(json::parse(l));
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0]["error"], "\"glove_raw\" must have 22 values (one per sensor), got 0");
  EXPECT_EQ(rows[2]["error"], "\"glove_raw\" must have 22 values (one per sensor), got 25");
  EXPECT_TRUE(rows[3].contains("hand")) << "the good line is mapped";
}

#ifdef ULNA_HAVE_SIM
// A mistyped or missing command is a usage error (2) that names the nearest command and lists
// the commands of that level; at every level (ulna, ulna glove, ulna node).
TEST(CliErrors, UnknownCommandsSuggestTheNearestAndListTheCommands) {
  struct Case {
    const char* args;
    const char* says;
    const char* lists;
  };
  for (const Case& c : {Case{"rnu", "unknown command 'rnu' - did you mean 'run'?", "  report "},
                        Case{"raport", "did you mean 'report'?", "  run "},
                        Case{"glove synt", "unknown command 'synt' for 'ulna glove' - did you mean 'synth'?", "  layouts "},
                        Case{"frobnicate", "unknown command 'frobnicate'\n", "  ik "},
                        Case{"", "'ulna' needs a command.", "  run "}, Case{"bench", "'ulna bench' needs a command.", "  ik "}}) {
    const Outcome o = sh(c.args);
    EXPECT_EQ(o.code, 2) << c.args;
    EXPECT_NE(o.err.find(c.says), std::string::npos) << c.args << ": " << o.err;
    EXPECT_NE(o.err.find(c.lists), std::string::npos) << c.args << ": " << o.err;
  }
  EXPECT_EQ(sh("frobnicate").err.find("did you mean"), std::string::npos) << "no suggestion when nothing is near";
  const Outcome opt = sh("run --bogus");  // a bad option keeps the parser's own message
  EXPECT_EQ(opt.code, 2);
  EXPECT_NE(opt.err.find("--bogus"), std::string::npos) << opt.err;
}

TEST(CliErrors, HostileRunInputsFailBeforeTheRunWithTheirReason) {
  EXPECT_EQ(sh("run --headless --scenario reach --duration -3").code, 2);
  const Outcome no_dir = sh("run --headless --quiet --scenario reach --report /nonexistent/dir/r.json");
  EXPECT_EQ(no_dir.code, 1);
  EXPECT_NE(no_dir.err.find("cannot write the report /nonexistent/dir/r.json"), std::string::npos) << no_dir.err;
  const std::string negative = temp_file(
      "ulna_negative.jsonl", "{\"t\": -1, \"side\": \"right\", \"tracker\": {\"p\": [0.2, 0, -0.3], \"quat\": [1, 0, 0, 0]}}\n");
  const Outcome neg = sh("run --headless --quiet --session " + negative);
  EXPECT_EQ(neg.code, 1) << "once 0 cycles and exit 0";
  EXPECT_NE(neg.err.find("line 1: \"t\" = -1 s is outside [0, 86400] s"), std::string::npos) << neg.err;
  EXPECT_NE(neg.err.find("has no samples"), std::string::npos) << neg.err;
  const std::string bvh = temp_file("ulna_bad.bvh", "HIERARCHY\nROOT Hips\n{\nCHANNELS -3\n}\n");
  const Outcome b = sh("import-bvh " + bvh + " --out " + testing::TempDir() + "ulna_bad.jsonl");
  EXPECT_EQ(b.code, 1);
  EXPECT_NE(b.err.find(bvh + ":4: CHANNELS -3: a joint has 0 to 6 channels"), std::string::npos) << b.err;
}

// Every bad option value is a usage error (exit 2) naming the option and what it accepts, found
// before any work starts (no report, no episode begun). `--scenario grab` and `--episode-rate 33`
// once ran into the work and exited 1.
TEST(CliErrors, BadOptionValuesAreUsageErrorsNamingTheOptionAndTheAcceptedValues) {
  const std::string dir = testing::TempDir();
  const std::string report = dir + "ulna_usage_report.json";
  std::remove(report.c_str());
  struct Case {
    std::string args;
    const char* names;    ///< the option
    const char* accepts;  ///< something it accepts, or what is wrong
  };
  const std::vector<Case> cases = {
      {"run --headless --scenario grab --report " + report, "--scenario", "grasp"},
      {"record --scenario grab --out " + dir + "ulna_usage.jsonl", "--scenario", "cross-arms"},
      {"bench cycle --scenario grab", "--scenario", "reach"},
      {"run --headless --scenario reach --episode-rate 33 --report " + report, "--episode-rate", "divided by a whole number"},
      {"run --headless --scenario reach --episode-rate 33 --record-episode " + dir + "ulna_usage.hdf5", "--episode-rate", "1000"},
      {"run --headless --scenario reach --episode-rate 0", "--episode-rate", ""},
      {"run --headless --scenario reach --loop", "--loop", "--duration"},
      {"run --headless --scenario reach --record-hands " + dir + "ulna_usage_hands.jsonl", "--record-hands", "--xr"},
      {"run --headless --scenario reach --serve 127.0.0.1:99999", "--serve", "port"},
      {"run --headless --scenario reach --serve nowhere:8080", "--serve", "IP address"},
      {"glove synth --layout dataglove-5 --out " + dir + "ulna_usage.jsonl", "--layout", "cyberglove-22"},
      {"glove calibrate --layout dataglove-5 --session " + std::string(ULNA_SOURCE_DIR) + "/README.md --out y", "--layout",
       "webxr-hand"},
      {"glove synth --samples 0 --out " + dir + "ulna_usage.jsonl", "--samples", ""},
      {"sim --pose sitting", "--pose", "ready"},
      {"snapshot --pose sitting --out " + dir, "--pose", "zero"},
      {"snapshot --width 0 --out " + dir, "--width", ""},
      {"check --margin nan", "--margin", "finite"},
      {"run --headless --scenario reach --dex3-pressure-scale nan --report " + report, "--dex3-pressure-scale", "finite"},
      {"fk --chain right=a,b", "--chain", "--model"},
      // an input file that is not there (a file-kind option)
      {"run --headless --session " + dir + "ulna_no_such.jsonl", "--session", "ulna_no_such.jsonl"},
      {"run --headless --scenario reach --operator " + dir + "ulna_no_such.json", "--operator", "ulna_no_such.json"},
      {"calibrate --session " + dir + "ulna_no_such.jsonl --out " + dir + "ulna_usage_op.json", "--session", "ulna_no_such"},
      {"glove map --config " + dir + "ulna_no_such.json", "--config", "ulna_no_such"},
      {"import-bvh " + dir + "ulna_no_such.bvh --out " + dir + "ulna_usage.jsonl", "file", "ulna_no_such"},
  };
  for (const Case& c : cases) {
    const Outcome o = sh(c.args);
    EXPECT_EQ(o.code, 2) << c.args << ": " << o.err;
    EXPECT_NE(o.err.find(c.names), std::string::npos) << c.args << ": " << o.err;
    EXPECT_NE(o.err.find(c.accepts), std::string::npos) << c.args << ": " << o.err;
  }
  EXPECT_FALSE(std::ifstream(report).good()) << "no run started";
  EXPECT_FALSE(std::ifstream(report + ".partial").good()) << "no run started";
  if (sh("node --help").code == 0) {  // a build with Fast DDS
    for (const Case& c :
         std::vector<Case>{{"node operator --scenario grab", "--scenario", "glitch"},
                           {"node operator --retarget sideways", "--retarget", "posture"},
                           {"node robot --start-pose sitting", "--start-pose", "ready"},
                           {"node recorder " + dir + "ulna_usage.jsonl --episode-rate 33", "--episode-rate", "1000"}}) {
      const Outcome o = sh(c.args);
      EXPECT_EQ(o.code, 2) << c.args << ": " << o.err;
      EXPECT_NE(o.err.find(c.names), std::string::npos) << c.args << ": " << o.err;
      EXPECT_NE(o.err.find(c.accepts), std::string::npos) << c.args << ": " << o.err;
    }
  }
  EXPECT_EQ(sh("run --headless --quiet --scenario reach --duration 0.05 --episode-rate 50").code, 0)
      << "a rate that divides 1 kHz";
}

// A chain given by joint names that names one twice, or whose joints are not one path down the
// tree in order, is refused (a command-line value: exit 2) by every command that takes one.
// A chain naming right_shoulder_pitch twice was once solved "ok" with joints MuJoCo put 3 cm off.
TEST(CliErrors, AChainNamingAJointTwiceOrNotInOrderIsRefused) {
  const std::string model = std::string(ULNA_SOURCE_DIR) + "/models/unitree_h1/scene.xml";
  const std::string pose = "{\"q\": [0.3, -0.2, 0.1, 1.0]}\n";
  struct Case {
    const char* chain;
    const char* says;
  };
  for (const Case& c :
       {Case{"right=right_shoulder_pitch,right_shoulder_pitch,right_shoulder_yaw,right_elbow", "named twice"},
        Case{"right=right_shoulder_pitch,right_shoulder_roll,right_shoulder_pitch,right_elbow", "named twice"},
        Case{"right=right_elbow,right_shoulder_pitch,right_shoulder_roll,right_shoulder_yaw", "does not come after"},
        Case{"right=right_shoulder_pitch,right_shoulder_roll,left_shoulder_yaw,right_elbow", "does not come after"},
        Case{"right=right_shoulder_pitch,right_shoulder_roll,right_shoulder_yaw,no_such_joint", "no joint"},
        Case{"middle=right_shoulder_pitch", "right or left"},
        Case{"right=right_shoulder_pitch --chain right=right_shoulder_roll", "given twice"}}) {
    for (const std::string cmd : {"fk", "ik", "arm", "bench ik --solves 1000 --kdl-solves 10"}) {
      const Outcome o = sh(cmd + " --model " + model + " --chain " + c.chain, cmd == "fk" ? pose : "");
      EXPECT_EQ(o.code, 2) << cmd << " " << c.chain << ": " << o.err;
      EXPECT_NE(o.err.find("--chain"), std::string::npos) << cmd << " " << c.chain << ": " << o.err;
      EXPECT_NE(o.err.find(c.says), std::string::npos) << cmd << " " << c.chain << ": " << o.err;
    }
  }
  const Outcome good =
      sh("fk --model " + model + " --chain right=right_shoulder_pitch,right_shoulder_roll,right_shoulder_yaw,right_elbow", pose);
  EXPECT_EQ(good.code, 0) << good.err;
}

// Whatever `ulna ik --model` answers ok for reproduces the pose through `ulna fk --model`
// (MuJoCo's kinematics): the elbow point, the forearm's direction (`ulna arm`'s
// forearm_direction_in_tracker) and, where a joint rolls the forearm, the whole orientation.
TEST(CliChain, WhatIkAnswersOkForFkReproduces) {
  for (const char* name : {"models/unitree_h1/scene.xml", "models/unitree_g1/scene.xml", "tests/data/booster_t1_arms.xml"}) {
    const std::string model = std::string(ULNA_SOURCE_DIR) + "/" + name;
    const Outcome arm = sh("arm --model " + model);
    ASSERT_EQ(arm.code, 0) << name << ": " << arm.err;
    const json described = json::parse(arm.out);
    for (const char* side : {"right", "left"}) {
      const json& chain = described[side];
      // joints after the elbow: the whole orientation is the answer's (docs/arm_chains.md)
      const std::size_t n = chain["joints"].size();
      std::size_t elbow_at = 0;
      while (elbow_at < n && chain["joints"][elbow_at]["name"] != chain["elbow"]) ++elbow_at;
      const bool rolls = elbow_at + 1 < n;
      std::mt19937 rng(7);
      std::string qs;
      for (int k = 0; k < 200; ++k) {  // random joints within the limits (10 % inside each)
        json q = json::array();
        for (const auto& j : chain["joints"]) {
          const double lo = j["lower"].get<double>(), hi = j["upper"].get<double>();
          q.push_back(std::uniform_real_distribution<double>(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo))(rng));
        }
        qs += json{{"q", q}}.dump() + "\n";
      }
      const std::string arm_opts = " --model " + model + " --side " + side;
      const Outcome fk = sh("fk" + arm_opts, qs);
      ASSERT_EQ(fk.code, 0) << fk.err;
      const Outcome ik = sh("ik" + arm_opts, fk.out);
      std::string answers;  // the ok answers' joints, through fk again
      std::vector<json> asked;
      std::istringstream fk_lines(fk.out), ik_lines(ik.out);
      for (std::string a, b; std::getline(fk_lines, a) && std::getline(ik_lines, b);) {
        const json solved = json::parse(b);
        if (solved["status"] != "ok") continue;
        asked.push_back(json::parse(a));
        answers += json{{"q", solved["q"]}}.dump() + "\n";
      }
      EXPECT_GE(asked.size(), 100u) << name << " " << side << ": not a vacuous check";
      const Outcome again = sh("fk" + arm_opts, answers);
      ASSERT_EQ(again.code, 0) << again.err;
      std::istringstream again_lines(again.out);
      const json& f_T = chain["forearm_direction_in_tracker"];
      std::size_t k = 0;
      for (std::string l; std::getline(again_lines, l); ++k) {
        ASSERT_LT(k, asked.size());
        const json got = json::parse(l);
        const json &R_asked = asked[k]["tracker"]["R"], &R_got = got["tracker"]["R"];
        double elbow = 0.0, direction = 0.0, orientation = 0.0;  // the largest component of each miss
        for (int i = 0; i < 3; ++i) {
          elbow = std::max(elbow, std::abs(got["elbow"][i].get<double>() - asked[k]["elbow"][i].get<double>()));
          double d = 0.0;  // (R_asked - R_got) f_T, row i
          for (int c = 0; c < 3; ++c) {
            const double dR = R_asked[i][c].get<double>() - R_got[i][c].get<double>();
            d += dR * f_T[c].get<double>();
            orientation = std::max(orientation, std::abs(dR));
          }
          direction = std::max(direction, std::abs(d));
        }
        // 1e-6: the bound an ok answer is held to (sim::kChainReproduceTolerance)
        EXPECT_LT(elbow, 1e-6) << name << " " << side << " pose " << k;
        EXPECT_LT(direction, 1e-6) << name << " " << side << " pose " << k;
        if (rolls) {
          EXPECT_LT(orientation, 1e-6) << name << " " << side << " pose " << k;
        }
      }
      EXPECT_EQ(k, asked.size());
    }
  }
}

// A calibration that failed is never used, and one from no usable samples is an error.
TEST(CliErrors, FailedCalibrationsAreNeverUsed) {
  const std::string dir = testing::TempDir() + "ulna_failed_cal_" + std::to_string(getpid());
  // no usable samples: an empty session, a session of bad lines (it once wrote the defaults, exit 0)
  const std::string empty = temp_file("ulna_cal_empty.jsonl", "");
  const std::string bad = temp_file("ulna_cal_bad.jsonl", "not json\n{\"t\": -1, \"side\": \"right\"}\n{\"t\": 0.1}\n");
  for (const auto& [session, says] :
       std::vector<std::pair<std::string, std::string>>{{empty, "0 lines read, 0 skipped"}, {bad, "3 lines read, 3 skipped"}}) {
    std::remove((dir + ".json").c_str());
    const Outcome o = sh("calibrate --session " + session + " --out " + dir + ".json");
    EXPECT_EQ(o.code, 1) << session;
    EXPECT_NE(o.err.find(session + ": no usable calibration samples: " + says), std::string::npos) << o.err;
    EXPECT_FALSE(std::ifstream(dir + ".json").good()) << "no calibration written";
    const Outcome g = sh("glove calibrate --session " + session + " --out " + dir + ".json");
    EXPECT_EQ(g.code, 1) << session;
    EXPECT_NE(g.err.find(session + ": no usable calibration samples: " + says), std::string::npos) << g.err;
  }
  EXPECT_NE(sh("calibrate --session " + bad + " --out " + dir + ".json").err.find("line 1: malformed JSON"), std::string::npos)
      << "the first reasons";
  // an operator calibration marked failed: refused by the run and by retarget, naming the file
  const std::string session = dir + "_session.jsonl", op = dir + "_operator.json";
  ASSERT_EQ(
      sh("import-bvh " + std::string(ULNA_SOURCE_DIR) + "/data/bvh/test_arms.bvh --out " + session + " --operator-out " + op)
          .code,
      0);
  ASSERT_EQ(sh("run --headless --quiet --duration 0.05 --session " + session + " --operator " + op).code, 0);
  json calibration = json::parse(std::ifstream(op));
  calibration["calibration"] = {{"right", {{"ok", true}}},
                                {"left", {{"ok", false}, {"problems", {"the lengths are not determined"}}}}};
  std::ofstream(op) << calibration.dump(2);
  std::stringstream samples;
  samples << std::ifstream(session).rdbuf();
  for (const std::string& cmd :
       {"run --headless --quiet --duration 0.05 --session " + session + " --operator " + op, "retarget --operator " + op}) {
    const Outcome o = sh(cmd, samples.str());
    EXPECT_EQ(o.code, 1) << cmd;
    EXPECT_NE(o.err.find(op + ": operator calibration: \"calibration.left.ok\" is false"), std::string::npos) << o.err;
    EXPECT_NE(o.err.find("the lengths are not determined"), std::string::npos) << o.err;
  }
  // a glove configuration marked failed: refused by glove map and by the run
  const std::string calib = dir + "_glove.jsonl", glove = dir + "_glove.json";
  ASSERT_EQ(sh("glove synth --out " + calib).code, 0);
  ASSERT_EQ(sh("glove calibrate --session " + calib + " --out " + glove).code, 0);
  json g = json::parse(std::ifstream(glove));
  g["calibration"]["ok"] = false;
  g["calibration"]["problems"] = {"sensor thumb_mcp: no fist samples"};
  std::ofstream(glove) << g.dump(2);
  const std::string raw = "{\"glove_raw\": [" + [] {
    std::string v;
    for (int i = 0; i < 22; ++i) v += i ? ", 100" : "100";
    return v;
  }() + "]}\n";
  const std::string raw_session = temp_file(
      "ulna_cal_raw.jsonl", "{\"t\": 0, \"side\": \"right\", \"glove_raw\": " + json::parse(raw)["glove_raw"].dump() + "}\n");
  for (const std::string& cmd :
       {"glove map --config " + glove, "run --headless --quiet --duration 0.05 --session " + raw_session + " --glove " + glove}) {
    const Outcome o = sh(cmd, raw);
    EXPECT_EQ(o.code, 1) << cmd;
    EXPECT_NE(o.err.find(glove + ": glove configuration: \"calibration.ok\" is false"), std::string::npos) << o.err;
  }
  // retarget whose every output is invalid: exit 1 (it once wrote zeros, status invalid, exit 0)
  const std::string nan_tracker =
      "{\"t\": 0, \"side\": \"right\", \"tracker\": {\"p\": [null, 0, -0.3], \"quat\": [1, 0, 0, 0]}}\n";
  const Outcome rt = sh("retarget", nan_tracker + nan_tracker);
  EXPECT_EQ(rt.code, 1) << rt.out;
  EXPECT_NE(rt.err.find("2 of 2 tracker samples could not be solved"), std::string::npos) << rt.err;
  EXPECT_EQ(sh("retarget", "").code, 1) << "no tracker samples";
}

// The lines a run's session reader skipped are in the report (count and first reasons) and in
// the summary; the summary counts every kind of rejected sample, named.
TEST(CliErrors, SkippedSessionLinesAndEveryRejectedSampleAreReported) {
  std::stringstream good;
  good << std::ifstream(std::string(ULNA_SOURCE_DIR) + "/data/sessions/reach_noisy.jsonl").rdbuf();
  const std::string session = temp_file(
      "ulna_skipped.jsonl", "not json\n" + good.str() + "{\"t\": 1e9, \"side\": \"right\"}\n{\"side\": \"up\", \"t\": 1}\n");
  const std::string report = testing::TempDir() + "ulna_skipped_report.json";
  const Outcome o = sh("run --headless --duration 0.5 --session " + session + " --report " + report);
  ASSERT_EQ(o.code, 0) << o.err;
  const json r = json::parse(std::ifstream(report));
  const json& in = r["input"];
  EXPECT_EQ(in["session_lines_skipped"], 3) << "the report once said nothing of them";
  EXPECT_EQ(in["session_lines"], 2604 + 3);
  ASSERT_EQ(in["session_skip_reasons"].size(), 3u);
  EXPECT_EQ(in["session_skip_reasons"][0].get<std::string>().rfind("line 1: malformed JSON", 0), 0u)
      << in["session_skip_reasons"];
  EXPECT_NE(o.err.find("session: 3 of 2607 lines skipped"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("    line 2606: "), std::string::npos) << o.err;
  // the glitch scenario unplugs a glove: its rejected samples are in the summary's total, named
  const std::string glitch_report = testing::TempDir() + "ulna_glitch_report.json";
  const Outcome gl = sh("run --headless --scenario glitch --report " + glitch_report);
  ASSERT_EQ(gl.code, 0) << gl.err;
  const json gr = json::parse(std::ifstream(glitch_report));
  const long trackers = gr["input"]["rejected"].get<long>(), gloves = gr["input"]["glove_rejected"].get<long>();
  EXPECT_GT(gloves, 0);
  EXPECT_EQ(gr["input"]["rejected_total"].get<long>(), trackers + gloves + gr["input"]["head_rejected"].get<long>());
  const std::string line = "input: " + std::to_string(trackers + gloves) + " rejected: trackers " + std::to_string(trackers);
  EXPECT_NE(gl.err.find(line), std::string::npos) << line << "\n" << gl.err;
  EXPECT_NE(gl.err.find("gloves " + std::to_string(gloves) + ", head 0"), std::string::npos) << gl.err;
}

TEST(CliErrors, ReportsThatAreNotRunReportsFail) {
  const std::string empty = temp_file("ulna_empty_report.json", "{}");
  const std::string latency = temp_file("ulna_latency_report.json", "{\"latency_us\": {}, \"transport_latency_us\": {}}");
  const std::string deep = temp_file("ulna_deep_report.json", std::string(100000, '[') + std::string(100000, ']'));
  const Outcome cmp = sh("report " + empty + " --compare " + empty);
  EXPECT_EQ(cmp.code, 1) << "once \"0 checks, 0 outside the tolerances\" and exit 0";
  const Outcome row = sh("report " + latency + " --latency-row x");
  EXPECT_EQ(row.code, 1) << "once zeros read past the end, exit 0";
  EXPECT_NE(row.err.find("latency_us.median"), std::string::npos) << row.err;
  const Outcome d = sh("report " + deep + " --html " + testing::TempDir() + "ulna_deep.html");
  EXPECT_EQ(d.code, 1) << "once a stack overflow";
  EXPECT_NE(d.err.find("nested deeper than 64 levels"), std::string::npos) << d.err;
  const Outcome mass = sh("mass", "{\"joints\": {\"right_elbow\": \"x\"}}\n{\"joints\": {\"right_elbow\": -1}}\n");
  EXPECT_EQ(mass.code, 1) << "an error line fails the command";
}
#endif

}  // namespace
