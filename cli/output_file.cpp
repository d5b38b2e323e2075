#include "output_file.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <system_error>

namespace natmo::cli {

namespace fs = std::filesystem;

OutputFile::OutputFile(fs::path path, Mode mode) : path_(std::move(path)) {
  std::error_code ec;
  const fs::file_status status = fs::status(path_, ec);
  const bool special = fs::exists(status) && !fs::is_regular_file(status);
  written_ = mode == Mode::kAtomic && !special
                 ? fs::path(path_.string() + ".tmp")
                 : path_;
  file_ = std::fopen(written_.c_str(), "w");
  if (file_ == nullptr) fail(errno);
}

OutputFile::~OutputFile() {
  if (file_ == nullptr) return;
  std::fclose(file_);
  if (written_ != path_) {
    std::error_code ignored;
    fs::remove(written_, ignored);
  }
}

void OutputFile::write(std::string_view text) {
  if (std::fwrite(text.data(), 1, text.size(), file_) != text.size())
    fail(errno);
}

void OutputFile::flush() {
  if (std::fflush(file_) != 0 || std::ferror(file_)) fail(errno);
}

void OutputFile::commit() {
  flush();
  std::FILE* file = file_;
  file_ = nullptr;
  if (std::fclose(file) != 0) {
    const int error_number = errno;
    if (written_ != path_) {
      std::error_code ignored;
      fs::remove(written_, ignored);
    }
    fail(error_number);
  }
  if (written_ == path_) return;
  std::error_code ec;
  fs::rename(written_, path_, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(written_, ignored);
    throw OutputError(
        fmt::format("cannot write '{}': {}", path_.string(), ec.message()));
  }
}

void OutputFile::fail(int error_number) {
  throw OutputError(fmt::format(
      "cannot write '{}': {}", path_.string(),
      error_number != 0 ? std::strerror(error_number) : "write error"));
}

void create_output_folder(const fs::path& folder, std::string_view option) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (!ec && !fs::is_directory(folder, ec) && !ec) {
    ec = std::make_error_code(std::errc::not_a_directory);
  }
  if (ec) {
    throw OutputError(fmt::format(
        "{}: cannot create the folder '{}': {}; give {} a folder that can be created and written to",
        option, folder.string(), ec.message(), option));
  }
}

void write_output_file(const fs::path& path, std::string_view text) {
  OutputFile out(path, OutputFile::Mode::kAtomic);
  out.write(text);
  out.commit();
}

}  // namespace natmo::cli
