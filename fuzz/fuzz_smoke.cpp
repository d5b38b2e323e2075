// The fuzz target's smoke run, for the test suite: seeded mutations of the
// seed inputs (task files given as folders or files) through
// LLVMFuzzerTestOneInput, a fixed number of runs, so that the same seed
// tries the same inputs on any machine. A crash fails the test as a signal,
// after the handler wrote the input that crashed (--crash-file) so that it
// can become a golden test. It also checks that the dictionary holds every
// keyword and unit.
//   fuzz_frontend_smoke --seed 1 --runs 3000 --dict natmo.dict INPUT...
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "natmo/compiler/keywords.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size);

namespace {

namespace fs = std::filesystem;

// The input being run and where to write it should it crash; read by the
// signal handler, so plain data.
const char* g_input = nullptr;
std::size_t g_input_size = 0;
char g_crash_path[4096] = {};

extern "C" void write_crashing_input(int signal) {
  const int fd = open(g_crash_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0) {
    std::size_t done = 0;
    while (done < g_input_size) {
      const ssize_t n = write(fd, g_input + done, g_input_size - done);
      if (n <= 0) break;
      done += static_cast<std::size_t>(n);
    }
    close(fd);
  }
  std::signal(signal, SIG_DFL);
  std::raise(signal);
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The quoted entries of a libFuzzer dictionary ("word" or name="word").
std::vector<std::string> read_dictionary(const fs::path& path) {
  std::vector<std::string> words;
  std::istringstream lines(read_text(path));
  std::string line;
  while (std::getline(lines, line)) {
    const std::size_t open = line.find('"');
    const std::size_t close = line.rfind('"');
    if (line.empty() || line[0] == '#' || open == std::string::npos ||
        close <= open) {
      continue;
    }
    // The escapes libFuzzer reads: \\, \" and \xHH.
    std::string word;
    for (std::size_t i = open + 1; i < close; ++i) {
      if (line[i] == '\\' && i + 1 < close && line[i + 1] == 'x' &&
          i + 3 < close) {
        word +=
            static_cast<char>(std::stoi(line.substr(i + 2, 2), nullptr, 16));
        i += 3;
      } else if (line[i] == '\\' && i + 1 < close) {
        word += line[++i];
      } else {
        word += line[i];
      }
    }
    words.push_back(word);
  }
  return words;
}

struct Mutator {
  std::mt19937_64 rng;
  const std::vector<std::string>& dictionary;
  const std::vector<std::string>& inputs;

  std::size_t below(std::size_t n) {
    return n == 0 ? 0
                  : std::uniform_int_distribution<std::size_t>(0, n - 1)(rng);
  }
  std::size_t place(const std::string& text) { return below(text.size() + 1); }

  // One of the edits libFuzzer makes most, and deep nesting, which it finds
  // least.
  void mutate(std::string& text) {
    switch (below(8)) {
      case 0:  // a byte changed
        if (!text.empty())
          text[below(text.size())] = static_cast<char>(below(256));
        break;
      case 1: {  // a range deleted
        const std::size_t at = place(text);
        text.erase(at, below(std::min<std::size_t>(text.size() - at, 64) + 1));
        break;
      }
      case 2: {  // a range repeated
        const std::size_t at = place(text);
        const std::string piece = text.substr(at, below(32) + 1);
        text.insert(place(text), piece);
        break;
      }
      case 3:  // a word of the language
      case 4:
        text.insert(place(text),
                    " " + dictionary[below(dictionary.size())] + " ");
        break;
      case 5: {  // a line of another input
        const std::string& other = inputs[below(inputs.size())];
        const std::size_t from = other.rfind('\n', place(other));
        const std::size_t begin = from == std::string::npos ? 0 : from + 1;
        const std::size_t end = other.find('\n', begin);
        text.insert(place(text), other.substr(begin, end - begin + 1));
        break;
      }
      case 6: {  // nesting
        const std::size_t depth = below(300) + 1;
        const std::size_t at = place(text);
        text.insert(at, std::string(depth, "([-"[below(3)]));
        break;
      }
      default: {  // a number at an edge
        static const char* const kNumbers[] = {"0",
                                               "-0",
                                               "1e308",
                                               "1e400",
                                               "1e-400",
                                               "3000000000",
                                               "nan",
                                               "inf",
                                               "1.5e",
                                               "0.0000000001",
                                               "9999999999999999999999"};
        text.insert(place(text), kNumbers[below(std::size(kNumbers))]);
        break;
      }
    }
  }
};

int usage() {
  std::fprintf(
      stderr,
      "usage: fuzz_frontend_smoke [--seed S] [--runs N] [--dict FILE] [--crash-file FILE] INPUT...\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t seed = 1;
  long runs = 1000;
  fs::path dict_path, crash_path = "fuzz_smoke_crash.natmo";
  std::vector<fs::path> sources;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (i + 1 < argc && arg == "--seed") {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (i + 1 < argc && arg == "--runs") {
      runs = std::strtol(argv[++i], nullptr, 10);
    } else if (i + 1 < argc && arg == "--dict") {
      dict_path = argv[++i];
    } else if (i + 1 < argc && arg == "--crash-file") {
      crash_path = argv[++i];
    } else if (!arg.empty() && arg[0] == '-') {
      return usage();
    } else {
      sources.push_back(arg);
    }
  }
  if (dict_path.empty() || sources.empty() || runs < 0) return usage();

  const std::vector<std::string> dictionary = read_dictionary(dict_path);
  const std::set<std::string> listed(dictionary.begin(), dictionary.end());
  int missing = 0;
  for (const auto& keyword : natmo::compiler::keywords()) {
    if (!listed.count(std::string(keyword.word))) {
      std::fprintf(stderr, "%s: the keyword '%s' is missing; add it\n",
                   dict_path.c_str(), std::string(keyword.word).c_str());
      ++missing;
    }
  }
  for (std::string_view unit : natmo::compiler::unit_words()) {
    if (!listed.count(std::string(unit))) {
      std::fprintf(stderr, "%s: the unit '%s' is missing; add it\n",
                   dict_path.c_str(), std::string(unit).c_str());
      ++missing;
    }
  }
  if (missing > 0) return 1;

  // The seed inputs, in a fixed order.
  std::vector<fs::path> files;
  for (const fs::path& source : sources) {
    if (fs::is_directory(source)) {
      for (const auto& entry : fs::recursive_directory_iterator(source)) {
        if (entry.is_regular_file() && entry.path().extension() == ".natmo")
          files.push_back(entry.path());
      }
    } else {
      files.push_back(source);
    }
  }
  std::sort(files.begin(), files.end());
  std::vector<std::string> inputs;
  for (const fs::path& file : files) inputs.push_back(read_text(file));
  if (inputs.empty()) {
    std::fprintf(stderr, "fuzz_frontend_smoke: no .natmo inputs found\n");
    return 1;
  }

  const std::string crash_name = crash_path.string();
  if (crash_name.size() >= sizeof(g_crash_path)) return usage();
  crash_name.copy(g_crash_path, crash_name.size());
  for (int signal : {SIGSEGV, SIGABRT, SIGBUS, SIGFPE, SIGILL, SIGTRAP})
    std::signal(signal, write_crashing_input);

  const auto begin = std::chrono::steady_clock::now();
  Mutator mutator{std::mt19937_64(seed), dictionary, inputs};
  auto run = [&](const std::string& text) {
    g_input = text.data();
    g_input_size = text.size();
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(text.data()),
                           text.size());
  };
  for (const std::string& input : inputs) run(input);
  for (long k = 0; k < runs; ++k) {
    std::string text = inputs[mutator.below(inputs.size())];
    const std::size_t edits = mutator.below(4) + 1;
    for (std::size_t e = 0; e < edits; ++e) mutator.mutate(text);
    run(text);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin)
          .count();
  std::printf(
      "fuzz_frontend_smoke: %zu seed inputs and %ld mutations (seed %llu) in %.2f s, no crash\n",
      inputs.size(), runs, static_cast<unsigned long long>(seed), seconds);
  return 0;
}
