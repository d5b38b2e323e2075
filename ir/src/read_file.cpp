#include "natmo/ir/read_file.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace natmo {

namespace {

// Why a file of this type is not read, or "" for a regular file.
std::string not_regular(mode_t mode) {
  if (S_ISREG(mode)) return "";
  if (S_ISDIR(mode)) return "it is a directory";
  if (S_ISFIFO(mode)) return "it is a FIFO (named pipe), not a regular file";
  if (S_ISCHR(mode)) return "it is a character device, not a regular file";
  if (S_ISBLK(mode)) return "it is a block device, not a regular file";
  if (S_ISSOCK(mode)) return "it is a socket, not a regular file";
  return "it is not a regular file";
}

std::string too_large() {
  return fmt::format("it is larger than {} MiB, the most natmo reads",
                     kMaxInputFileBytes >> 20);
}

// Closes the descriptor on every path out.
struct FileDescriptor {
  int fd = -1;
  ~FileDescriptor() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

bool read_regular_file(const std::string& path, std::string* text,
                       std::string* error) {
  // stat first, so that a device is never opened (opening one can have
  // effects); fstat after opening, so that the file read is the one checked.
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) {
    *error = std::strerror(errno);
    return false;
  }
  if (std::string why = not_regular(info.st_mode); !why.empty()) {
    *error = why;
    return false;
  }
  // O_NONBLOCK: a FIFO swapped in after the stat must not block the open.
  FileDescriptor file{
      ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY)};
  if (file.fd < 0) {
    *error = std::strerror(errno);
    return false;
  }
  if (::fstat(file.fd, &info) != 0) {
    *error = std::strerror(errno);
    return false;
  }
  if (std::string why = not_regular(info.st_mode); !why.empty()) {
    *error = why;
    return false;
  }
  if (static_cast<std::size_t>(info.st_size) > kMaxInputFileBytes) {
    *error = too_large();
    return false;
  }
  std::string content;
  content.reserve(static_cast<std::size_t>(info.st_size));
  char buffer[65536];
  while (true) {
    const ssize_t n = ::read(file.fd, buffer, sizeof buffer);
    if (n < 0) {
      if (errno == EINTR) continue;
      *error = std::strerror(errno);
      return false;
    }
    if (n == 0) break;
    content.append(buffer, static_cast<std::size_t>(n));
    // A file that grows while it is read is bounded too.
    if (content.size() > kMaxInputFileBytes) {
      *error = too_large();
      return false;
    }
  }
  *text = std::move(content);
  return true;
}

}  // namespace natmo
