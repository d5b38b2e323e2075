// Every file a subcommand writes as its result (trajectory.csv,
// summary.json, the JUnit report, the bench JSON) goes through OutputFile,
// so that a write that fails anywhere (disk full, a path that cannot be
// created) is reported the same way: OutputError, "cannot write 'PATH':
// REASON", exit status 1. Lost results must never look like a success.
#pragma once

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace natmo::cli {

// main() prints it as "natmo: error: <message>" and exits with kExitFailure:
// the command ran, but its results are not where it was told to put them.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class OutputFile {
 public:
  enum class Mode {
    // Written in place: readers may watch it grow (trajectory.csv).
    kStreamed,
    // Written to PATH.tmp and renamed over PATH by commit(): PATH is either
    // the previous file or the whole new one, never a partial one.
    kAtomic,
  };

  // Opens (creates or truncates) the file; throws OutputError when it
  // cannot. A PATH that exists and is not a regular file (/dev/stdout,
  // /dev/full) is written in place whatever the mode: rename would replace
  // the device.
  OutputFile(std::filesystem::path path, Mode mode);
  ~OutputFile();  // without commit(): closes, and removes the .tmp file
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  // Buffered; errors surface at flush() or commit() at the latest.
  void write(std::string_view text);
  void flush();   // throws OutputError when the data could not be written
  void commit();  // flush, close and (kAtomic) rename; throws OutputError

  const std::filesystem::path& path() const { return path_; }

 private:
  [[noreturn]] void fail(int error_number);

  std::filesystem::path path_;
  std::filesystem::path written_;  // path_ or its .tmp
  std::FILE* file_ = nullptr;
};

// Creates FOLDER (and its parents) for the results of `option` (--out);
// throws OutputError "--out: cannot create the folder 'FOLDER': REASON; ..."
// with the fix when it cannot be created or is not a folder.
void create_output_folder(const std::filesystem::path& folder,
                          std::string_view option);

// The whole of `text` as PATH, atomically (OutputFile::Mode::kAtomic).
void write_output_file(const std::filesystem::path& path,
                       std::string_view text);

}  // namespace natmo::cli
