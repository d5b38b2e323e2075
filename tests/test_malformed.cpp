// Malformed inputs (issue 17): each runs the built natmo on one bad input
// and checks that it is refused the documented way, with exit status 2 and
// a message that names the place. The run is under `timeout`, so a hang
// fails as status 124 and a crash as a signal, never as a passing test.
// The small inputs are files in tests/malformed/; the deep and huge inputs
// and the special files (FIFO, device, directory) are made here.
#include <fmt/format.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

const fs::path kCorpus = fs::path(NATMO_SOURCE_DIR) / "tests" / "malformed";
constexpr int kTimeoutSeconds = 60;  // a loaded machine; a hang is forever

std::string shell_quote(const std::string& text) {
  std::string quoted = "'";
  for (char c : text)
    quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// A fresh folder for the inputs this test makes, removed at exit.
struct ScratchFolder {
  fs::path path;
  ScratchFolder()
      : path(fs::temp_directory_path() /
             fmt::format("natmo_test_malformed_{}", getpid())) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~ScratchFolder() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
};
const fs::path& scratch() {
  static const ScratchFolder folder;
  return folder.path;
}

struct Outcome {
  int status = -1;  // exit status; -1 when natmo (or timeout) was signalled
  std::string err;
};

Outcome run_natmo(const std::vector<std::string>& args) {
  static int counter = 0;
  const fs::path err_path = scratch() / fmt::format("run_{}.err", counter++);
  std::string command = fmt::format("timeout -k 5 {} {}", kTimeoutSeconds,
                                    shell_quote(NATMO_EXE));
  for (const std::string& arg : args) command += ' ' + shell_quote(arg);
  command += " </dev/null >/dev/null 2>" + shell_quote(err_path.string());
  const int wait_status = std::system(command.c_str());
  Outcome outcome;
  outcome.status = WIFEXITED(wait_status) ? WEXITSTATUS(wait_status) : -1;
  outcome.err = read_text(err_path);
  return outcome;
}

// natmo `args` exits 2 and its stderr holds every one of `expected`.
void expect_refused(const std::vector<std::string>& args,
                    std::initializer_list<std::string> expected) {
  std::string shown;
  for (const std::string& arg : args)
    shown += ' ' + (arg.size() > 80 ? arg.substr(0, 80) + "..." : arg);
  INFO("natmo" << shown);
  const Outcome outcome = run_natmo(args);
  INFO("stderr: " << outcome.err.substr(0, 2000));
  CHECK(outcome.status == 2);
  for (const std::string& text : expected) {
    INFO("expected in stderr: " << text);
    CHECK(outcome.err.find(text) != std::string::npos);
  }
}

std::string corpus(const std::string& name) {
  return (kCorpus / name).string();
}

std::string write_file(const std::string& name, const std::string& text) {
  const fs::path path = scratch() / name;
  std::ofstream(path, std::ios::binary) << text;
  return path.string();
}

// A valid planar2r task with `potential p = BODY` on line 6.
std::string task_with_potential(const std::string& body) {
  return "use robot planar2r\ntask t {\n  start q [0.1, 0.2]\n"
         "  goal q [0.5, 0.5] stiffness 10\n  damping 5\n  potential p = " +
         body + "\n}\n";
}

std::string repeat(const std::string& text, int times) {
  std::string out;
  out.reserve(text.size() * static_cast<std::size_t>(times));
  for (int i = 0; i < times; ++i) out += text;
  return out;
}

}  // namespace

TEST_CASE("malformed: the corpus's task files each get their diagnostic",
          "[malformed]") {
  struct Case {
    const char* file;
    std::vector<std::string> expected;
  };
  const Case cases[] = {
      {"q_index_3e9.natmo",
       {"q_index_3e9.natmo:7:19: error: q[3000000000] is out of range: robot 'planar2r' has joints q[0] to q[1]"}},
      {"q_index_1e20.natmo",
       {"q_index_1e20.natmo:7:19: error: q[1e20] is out of range"}},
      {"potential_1e400.natmo",
       {"potential_1e400.natmo:7:17: error: the number '1e400' is out of range"}},
      {"goal_1e400.natmo",
       {"goal_1e400.natmo:5:11: error: the number '1e400' is out of range"}},
      {"import_dev_zero.natmo",
       {"import_dev_zero.natmo:2:8: error: cannot open '/dev/zero': it is a character device"}},
      {"robot_dev_zero.natmo",
       {"robot_dev_zero.natmo:2:11: error: cannot load robot '/dev/zero'",
        "character device"}},
      {"scene_from_directory.natmo",
       {"scene_from_directory.natmo:2:14: error: cannot read scene file '.': it is a directory"}},
      {"robot_mass_negative.natmo",
       {"robot_mass_negative.natmo:2:11: error: cannot load robot",
        "mass_negative.urdf", "link 'arm': the mass is -1"}},
      {"within_1e300.natmo",
       {"within_1e300.natmo:7:27: error: the time limit of `expect converged` must be at most 1000000 s, the longest time natmo simulates, but is 1e300 s"}},
      {"robot_zero_dof.natmo",
       {"robot_zero_dof.natmo:2:11: error: cannot load robot", "zero_dof.urdf",
        "at least one degree of freedom"}},
  };
  for (const Case& c : cases) {
    for (const char* command : {"check", "run"}) {
      std::vector<std::string> args = {command, corpus(c.file)};
      if (std::string(command) == "run") args.push_back("--quiet");
      const Outcome outcome = run_natmo(args);
      INFO("natmo " << command << " " << c.file);
      INFO("stderr: " << outcome.err);
      CHECK(outcome.status == 2);
      for (const std::string& text : c.expected) {
        INFO("expected in stderr: " << text);
        CHECK(outcome.err.find(text) != std::string::npos);
      }
    }
  }
}

TEST_CASE("malformed: degenerate URDFs are refused on load, naming the file",
          "[malformed]") {
  // The baseline loads: the refusals below come from what each file breaks.
  {
    const Outcome valid = run_natmo({"inspect", corpus("valid_arm.urdf")});
    INFO("stderr: " << valid.err);
    CHECK(valid.status == 0);
  }
  struct Case {
    const char* file;
    std::vector<std::string> expected;
  };
  const Case cases[] = {
      {"mass_negative.urdf", {"link 'arm': the mass is -1"}},
      {"mass_zero.urdf", {"joint 'shoulder' moves no mass or inertia"}},
      {"mass_nan.urdf",
       {"link 'arm': <mass value=\"nan\"> is not a finite number"}},
      {"mass_inf.urdf",
       {"link 'arm': <mass value=\"inf\"> is not a finite number"}},
      {"mass_1e400.urdf", {"<mass value=\"1e400\"> is not a finite number"}},
      {"inertial_origin_nan.urdf",
       {"link 'arm': <origin xyz=\"nan 0 0\"> is not three finite numbers"}},
      {"inertia_negative.urdf",
       {"link 'arm': the inertia is not positive semi-definite"}},
      {"zero_dof.urdf", {"at least one degree of freedom"}},
      {"single_link.urdf", {"at least one degree of freedom"}},
      {"mimic_joint.urdf",
       {"joint 'elbow' mimics joint 'shoulder' (<mimic>), which natmo does not support between the base and the tip",
        "make it fixed, or choose a tip above it"}},
  };
  for (const Case& c : cases) {
    std::vector<std::string> expected = {"natmo: error: ", c.file};
    expected.insert(expected.end(), c.expected.begin(), c.expected.end());
    INFO(c.file);
    const Outcome outcome = run_natmo({"inspect", corpus(c.file)});
    INFO("stderr: " << outcome.err);
    CHECK(outcome.status == 2);
    for (const std::string& text : expected) {
      INFO("expected in stderr: " << text);
      CHECK(outcome.err.find(text) != std::string::npos);
    }
  }
  // Above the mimic joint the chain is a plain arm.
  {
    const Outcome above =
        run_natmo({"inspect", corpus("mimic_joint.urdf"), "--tip", "arm"});
    INFO("stderr: " << above.err);
    CHECK(above.status == 0);
  }
  // A tip on the fixed base leaves nothing to inspect.
  expect_refused({"inspect", "panda_arm", "--tip", "panda_link0"},
                 {"has no moving joint", "--tip"});
}

// A chain of `joints` revolute joints, 1 mm apart, alternating about z and y.
std::string chain_urdf(int joints) {
  std::string urdf =
      "<?xml version=\"1.0\"?>\n<robot name=\"chain\">\n"
      "<link name=\"link0\"/>\n";
  for (int i = 1; i <= joints; ++i) {
    urdf += fmt::format(
        "<link name=\"link{0}\"><inertial><origin xyz=\"0.0005 0 0\"/>"
        "<mass value=\"0.01\"/><inertia ixx=\"1e-6\" ixy=\"0\" ixz=\"0\" "
        "iyy=\"1e-6\" iyz=\"0\" izz=\"1e-6\"/></inertial></link>\n"
        "<joint name=\"joint{0}\" type=\"revolute\"><parent link=\"link{1}\"/>"
        "<child link=\"link{0}\"/><origin xyz=\"0.001 0 0\"/>"
        "<axis xyz=\"{2}\"/><limit lower=\"-3\" upper=\"3\" velocity=\"10\" "
        "effort=\"100\"/></joint>\n",
        i, i - 1, i % 2 == 1 ? "0 0 1" : "0 1 0");
  }
  return urdf + "</robot>\n";
}

TEST_CASE("malformed: a 1,000-joint chain is checked and run, not crashed",
          "[malformed]") {
  // Its mass matrix (8 MB) is factorised by Eigen with buffers above the
  // stack-allocation limit: they must be aligned for the widest packet.
  constexpr int kJoints = 1000;
  write_file("chain1000.urdf", chain_urdf(kJoints));
  std::string start, goal;
  for (int i = 0; i < kJoints; ++i) {
    start += i == 0 ? "0" : ", 0";
    goal += i == 0 ? "0.001" : ", 0.001";
  }
  const std::string task = write_file(
      "chain1000.natmo", "use robot \"chain1000.urdf\"\ntask t {\n  start q [" +
                             start + "]\n  goal q [" + goal +
                             "] stiffness 1e-4\n  damping 1e-4\n}\n");
  const Outcome checked = run_natmo({"check", task});
  INFO("check stderr: " << checked.err.substr(0, 2000));
  CHECK(checked.status == 0);
  // 10 ms of a slow law: the run ends in a timeout (exit 1), fully logged.
  const fs::path out = scratch() / "chain1000_out";
  const Outcome ran =
      run_natmo({"run", task, "--duration", "0.01", "--out", out.string()});
  INFO("run stderr: " << ran.err.substr(0, 2000));
  CHECK(ran.status == 1);
  CHECK(read_text(out / "summary.json").find("\"status\": \"timeout\"") !=
        std::string::npos);
}

TEST_CASE("malformed: FIFOs, devices and directories are refused at once",
          "[malformed]") {
  const fs::path fifo_task = scratch() / "pipe.natmo";
  const fs::path fifo_urdf = scratch() / "pipe.urdf";
  REQUIRE(mkfifo(fifo_task.c_str(), 0600) == 0);
  REQUIRE(mkfifo(fifo_urdf.c_str(), 0600) == 0);
  const std::string fifo = "it is a FIFO (named pipe), not a regular file";
  expect_refused({"check", fifo_task.string()},
                 {"cannot open '" + fifo_task.string() + "': " + fifo});
  expect_refused({"fmt", fifo_task.string()}, {fifo});
  expect_refused({"run", fifo_task.string()}, {fifo});
  expect_refused({"inspect", fifo_urdf.string()}, {fifo});
  const std::string importer =
      write_file("imports_pipe.natmo", "import \"pipe.natmo\"\n");
  expect_refused(
      {"check", importer},
      {"imports_pipe.natmo:1:8: error: cannot open 'pipe.natmo': " + fifo});
  const std::string robot_pipe =
      write_file("robot_pipe.natmo",
                 "use robot \"pipe.urdf\"\ntask t {\n  start q []\n}\n");
  expect_refused({"check", robot_pipe}, {"robot_pipe.natmo:1:11", fifo});
  const std::string scene_pipe =
      write_file("scene_pipe.natmo", "scene s from \"pipe.natmo\"\n");
  expect_refused({"check", scene_pipe}, {"scene_pipe.natmo:1:14", fifo});

  const std::string device = "it is a character device, not a regular file";
  expect_refused({"check", "/dev/zero"}, {device});
  expect_refused({"inspect", "/dev/zero"}, {device});
  expect_refused({"run", "/dev/null"}, {device});

  // A regular file past the bound (sparse: no disk is used).
  const std::string huge = write_file("huge.natmo", "");
  fs::resize_file(huge, std::uintmax_t{100} << 20);
  expect_refused({"check", huge}, {"it is larger than 64 MiB"});
  fs::remove(huge);

  const fs::path folder = scratch() / "folder.urdf";
  fs::create_directories(folder);
  fs::create_directories(scratch() / "folder.json");
  expect_refused({"check", scratch().string()}, {"it is a directory"});
  expect_refused({"inspect", folder.string()}, {"it is a directory"});
  expect_refused({"run", (scratch() / "folder.json").string()},
                 {"cannot read", "it is a directory"});
}

TEST_CASE("malformed: deep and long expressions get a diagnostic at the place",
          "[malformed]") {
  const std::string deep = "nests more than 100 levels deep";
  const std::string long_one = "has more than 1000 operations";
  struct Case {
    const char* name;
    std::string body;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {"parens_5000", repeat("(", 5000) + "q[0]" + repeat(")", 5000), deep},
      {"parens_100000", repeat("(", 100000) + "q[0]" + repeat(")", 100000),
       deep},
      {"minus_100000", repeat("-", 100000) + "q[0]", deep},
      {"power_100000", repeat("q[0]^", 100000) + "2", deep},
      {"sin_100000", repeat("sin(", 100000) + "q[0]" + repeat(")", 100000),
       deep},
      {"index_nested", repeat("q[", 5000) + "0" + repeat("]", 5000), deep},
      {"sum_50000", "q[0]" + repeat(" + q[1]", 49999), long_one},
      // About 1 MB on one line.
      {"sum_1mb", "q[0]" + repeat("+q[1]", 200000), long_one},
      {"product_50000", "q[0]" + repeat(" * q[1]", 49999), long_one},
  };
  for (const Case& c : cases) {
    const std::string path =
        write_file(std::string(c.name) + ".natmo", task_with_potential(c.body));
    const std::string place = std::string(c.name) + ".natmo:6:";
    expect_refused({"check", path}, {place, c.expected});
    if (std::string(c.name) == "parens_5000") {
      expect_refused({"compile", path}, {place, c.expected});
      expect_refused({"fmt", path}, {place, c.expected});
      expect_refused({"run", path, "--quiet"}, {place, c.expected});
    }
  }
  // An IR file nested 200,000 deep is not a natmo IR, and says so.
  const std::string deep_json =
      write_file("deep.ir.json", repeat("[", 200000) + repeat("]", 200000));
  expect_refused({"run", deep_json}, {"deep.ir.json", "IR JSON"});
  // Just inside both limits: checked, lowered, differentiated and run.
  const std::string inside = write_file(
      "inside_limits.natmo",
      task_with_potential(repeat("sin(", 90) + "q[0]" + repeat(")", 90) +
                          repeat(" + 0.001 * q[1]^2", 240)));
  for (const char* command : {"check", "compile"}) {
    const Outcome outcome = run_natmo({command, inside});
    INFO(command << " stderr: " << outcome.err);
    CHECK(outcome.status == 0);
  }
  const Outcome ran = run_natmo({"run", inside, "--quiet", "--duration=0.01"});
  INFO("run stderr: " << ran.err);
  CHECK((ran.status == 0 || ran.status == 1));
}

TEST_CASE("malformed: option values out of range exit 2, naming the option",
          "[malformed]") {
  const std::string task = corpus("valid_planar2r.natmo");
  // The baseline runs: the refusals below come from the values.
  {
    const Outcome valid =
        run_natmo({"run", task, "--quiet", "--duration=0.01"});
    INFO("stderr: " << valid.err);
    CHECK((valid.status == 0 || valid.status == 1));
  }
  struct Case {
    const char* option;
    const char* value;
    const char* expected;
  };
  const Case cases[] = {
      {"--duration", "inf", "--duration: inf is not in (0, 1000000] s"},
      {"--duration", "-1", "--duration: -1 is not in (0, 1000000] s"},
      {"--duration", "0", "--duration: 0 is not in (0, 1000000] s"},
      {"--duration", "nan", "--duration: nan is not in (0, 1000000] s"},
      {"--duration", "1e19", "--duration: 1e19 is not in (0, 1000000] s"},
      {"--duration", "abc", "--duration: 'abc' is not a number"},
      {"--control-period", "0", "--control-period: 0 is not in [1e-09, 1] s"},
      {"--control-period", "-0.001", "--control-period: -0.001 is not in"},
      {"--control-period", "nan", "--control-period: nan is not in"},
      {"--control-period", "0.0015",
       "--control-period: the control period 0.0015 s must be a whole multiple of dt = 0.001 s"},
      {"--dt", "0", "--dt: 0 is not in [1e-09, 1] s"},
      {"--encoder-resolution", "-1",
       "--encoder-resolution: -1 is not in [0, inf) rad"},
      {"--velocity-noise", "nan", "--velocity-noise: nan is not in [0, inf)"},
      {"--payload", "1,nan,0,0", "--payload: nan is not a finite number"},
      {"--planner-margin", "nan", "--planner-margin: nan is not in [0, inf) m"},
      {"--planner-margin", "-1", "--planner-margin: -1 is not in [0, inf) m"},
      {"--waypoint-spacing", "-1", "--waypoint-spacing: -1 is not in [0, inf)"},
      {"--goal-influence-cap", "nan",
       "--goal-influence-cap: nan is not in [0, 1]"},
      {"--seed", "-1",
       "--seed: '-1' is not a whole number from 0 to 18446744073709551615"},
  };
  for (const Case& c : cases) {
    expect_refused(
        {"run", task, "--quiet", std::string(c.option) + "=" + c.value},
        {c.expected});
  }
  expect_refused({"test", task, "--duration=nan"},
                 {"--duration: nan is not in (0, 1000000] s"});
  // natmo bench mbm checks its values the same way, before any problem.
  const std::string problems =
      (fs::path(NATMO_SOURCE_DIR) / "tests" / "data" / "mbm_mini").string();
  expect_refused({"bench", "mbm", problems, "--duration=nan"},
                 {"--duration: nan is not in (0, 1000000] s"});
  expect_refused({"bench", "mbm", problems, "--goal-cap=2"},
                 {"--goal-cap: 2 is not in [0, 1]"});
  expect_refused({"bench", "mbm", problems, "--influence=-1"},
                 {"--influence: -1 is not in (0, inf) m"});
}

TEST_CASE("malformed: a byte-order mark and old Mac line ends are read",
          "[malformed]") {
  std::string task = read_text(corpus("valid_planar2r.natmo"));
  for (char& c : task) {
    if (c == '\n') c = '\r';
  }
  const std::string path = write_file("bom_cr.natmo", "\xEF\xBB\xBF" + task);
  for (const char* command : {"check", "compile"}) {
    const Outcome outcome = run_natmo({command, path});
    INFO(command << " stderr: " << outcome.err);
    CHECK(outcome.status == 0);
  }
  // A mistake in such a file is still shown at its line and column.
  const std::string broken =
      write_file("bom_cr_broken.natmo",
                 "\xEF\xBB\xBFuse robot planar2r\rtask t {\r"
                 "  start q [0.1, 0.2, 0.3]\r}\r");
  expect_refused({"check", broken}, {"bom_cr_broken.natmo:3:"});
}

TEST_CASE("malformed: run and compile give the diagnostics of check",
          "[malformed]") {
  // A syntax error (the lone `<`) and, after it, a wrong joint count and an
  // unknown stall class that only the checks would find.
  const std::string path =
      write_file("parity.natmo",
                 "use robot planar2r\ntask t {\n  start q [0.1, 0.2, 0.3]\n"
                 "  goal q [0.5, 0.5] stiffness 10\n  damping 5\n"
                 "  on stall replan\n  expect replans < 2\n"
                 "  expect stalled as saddel\n}\n");
  const Outcome check = run_natmo({"check", path});
  INFO("check stderr: " << check.err);
  CHECK(check.status == 2);
  CHECK(check.err.find("parity.natmo:7:") != std::string::npos);
  for (const char* command : {"compile", "run"}) {
    const Outcome other = run_natmo({command, path});
    INFO(command << " stderr: " << other.err);
    CHECK(other.status == 2);
    CHECK(other.err.substr(0, check.err.size()) == check.err);
    CHECK(other.err.find("saddel") == std::string::npos);
  }
}
