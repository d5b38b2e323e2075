// Golden tests: every tests/golden/*.natmo is a task file whose expected
// output is written at its end, as comment lines
//   # CHECK:STDOUT: <line>      # CHECK:STDERR: <line>
// The first line may say how to run it: `# RUN: check` (the default),
// `# RUN: parse` (AST dump), `# RUN: fmt` (canonical formatting). A file
// named fail_* must fail (exit 2) and every other file must pass: the runner
// asserts both ways. NATMO_GOLDEN_UPDATE=1 rewrites the expectations from the
// actual output. Files in subfolders (inputs/) are imported, not run.
// Also: every ```natmo block of docs/language.md must check clean.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "analysis_fixture.hpp"
#include "natmo/compiler/driver.hpp"
#include "natmo/compiler/formatter.hpp"
#include "natmo/compiler/parser.hpp"
#include "natmo/compiler/sema.hpp"

using namespace natmo::compiler;
namespace fs = std::filesystem;

namespace {

const std::string kStdout = "# CHECK:STDOUT:";
const std::string kStderr = "# CHECK:STDERR:";

struct Outcome {
  std::string out, err;
  int status = 0;
};

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::string line;
  std::istringstream in(text);
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

std::string read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

// The file without its expectations, and the expected output.
struct GoldenFile {
  std::string body;
  std::string mode = "check";
  Outcome expected;
};

GoldenFile split(const std::string& text) {
  GoldenFile golden;
  for (const std::string& line : split_lines(text)) {
    if (line.rfind(kStdout, 0) == 0 || line.rfind(kStderr, 0) == 0) {
      const bool is_out = line.rfind(kStdout, 0) == 0;
      std::string content = line.substr(kStdout.size());
      if (!content.empty() && content[0] == ' ') content.erase(0, 1);
      (is_out ? golden.expected.out : golden.expected.err) += content + "\n";
      continue;
    }
    golden.body += line + "\n";
  }
  const std::string run = "# RUN: ";
  if (golden.body.rfind(run, 0) == 0) {
    golden.mode =
        golden.body.substr(run.size(), golden.body.find('\n') - run.size());
  }
  return golden;
}

Outcome run(const std::string& name, const GoldenFile& golden) {
  Outcome outcome;
  auto c = load_string(name, golden.body);
  if (golden.mode == "parse") {
    for (const natmo::ast::File& file : c->files) {
      outcome.out += dump_ast(file, c->sources);
    }
  } else if (golden.mode == "fmt") {
    if (!c->diags.has_errors()) outcome.out = format(c->files[0], c->sources);
  } else if (golden.mode == "lower" || golden.mode == "explain") {
    std::ostringstream out, err;
    CompileOptions options;
    if (golden.mode == "explain") {
      check_if_parsed(*c);
      outcome.err = c->diags.render();
      outcome.status = c->diags.has_errors() ? 2 : 0;
      if (!c->diags.has_errors()) outcome.out = explain_hook()(*c);
      return outcome;
    }
    outcome.status = compile_text(name, golden.body, options, out, err);
    outcome.out = out.str();
    outcome.err = err.str();
    return outcome;
  } else {
    check_if_parsed(*c);
  }
  outcome.err = c->diags.render();
  outcome.status = c->diags.has_errors() ? 2 : 0;
  return outcome;
}

std::string with_expectations(const GoldenFile& golden, const Outcome& actual) {
  std::string body = golden.body;
  while (body.size() >= 2 && body[body.size() - 1] == '\n' &&
         body[body.size() - 2] == '\n') {
    body.pop_back();
  }
  std::string text = body + "\n";
  for (const std::string& line : split_lines(actual.out)) {
    text += kStdout + (line.empty() ? "" : " " + line) + "\n";
  }
  for (const std::string& line : split_lines(actual.err)) {
    text += kStderr + (line.empty() ? "" : " " + line) + "\n";
  }
  return text;
}

}  // namespace

TEST_CASE("golden files", "[front][golden]") {
  natmo_test::install_explain_hook();
  const fs::path dir = fs::path(NATMO_SOURCE_DIR) / "tests" / "golden";
  fs::current_path(dir);  // messages name files relative to it
  const char* update_env = std::getenv("NATMO_GOLDEN_UPDATE");
  const bool update = update_env && std::string(update_env) == "1";

  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.is_regular_file() && entry.path().extension() == ".natmo") {
      files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  const auto failing =
      std::count_if(files.begin(), files.end(), [](const fs::path& p) {
        return p.filename().string().rfind("fail_", 0) == 0;
      });
  CHECK(files.size() >= 60);
  CHECK(failing >= 30);

  int updated = 0;
  for (const fs::path& path : files) {
    const std::string name = path.filename().string();
    INFO("golden file tests/golden/" << name);
    const std::string text = read(path);
    const GoldenFile golden = split(text);
    const Outcome actual = run(name, golden);
    const bool expect_failure = name.rfind("fail_", 0) == 0;
    CHECK((actual.status != 0) == expect_failure);
    if (update) {
      const std::string rewritten = with_expectations(golden, actual);
      if (rewritten != text) {
        std::ofstream(path, std::ios::binary) << rewritten;
        ++updated;
      }
      continue;
    }
    CHECK(actual.out == golden.expected.out);
    CHECK(actual.err == golden.expected.err);
    // Every file that parses formats idempotently and to the same tree.
    auto parsed = load_string(name, golden.body);
    if (!parsed->diags.has_errors()) {
      const std::string once = format(parsed->files[0], parsed->sources);
      auto reparsed = load_string(name, once);
      REQUIRE_FALSE(reparsed->diags.has_errors());
      CHECK(format(reparsed->files[0], reparsed->sources) == once);
    }
  }
  if (update)
    WARN("NATMO_GOLDEN_UPDATE=1: rewrote " << updated << " golden files");
}

TEST_CASE("docs/language.md examples check clean", "[front][golden][docs]") {
  const fs::path path = fs::path(NATMO_SOURCE_DIR) / "docs" / "language.md";
  REQUIRE(fs::exists(path));
  fs::current_path(fs::path(NATMO_SOURCE_DIR) / "docs");
  const std::vector<std::string> lines = split_lines(read(path));
  int blocks = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i] != "```natmo") continue;
    std::string body;
    const std::size_t first = i + 1;
    for (++i; i < lines.size() && lines[i] != "```"; ++i)
      body += lines[i] + "\n";
    ++blocks;
    // Line numbers of messages count from the block's first line.
    auto c = load_string("language.md:" + std::to_string(first + 1), body);
    check_if_parsed(*c);
    INFO("docs/language.md block at line " << first + 1);
    CHECK(c->diags.render() == "");
  }
  CHECK(blocks >= 10);
}
