// SIGINT and SIGTERM handled alike while a command runs: each subcommand
// passes its own handler (it sets that command's flag), and the previous
// handlers come back when the guard ends.
#pragma once

#include <csignal>

namespace natmo::cli {

class InterruptHandlers {
 public:
  explicit InterruptHandlers(void (*handler)(int))
      : int_(std::signal(SIGINT, handler)),
        term_(std::signal(SIGTERM, handler)) {}
  ~InterruptHandlers() {
    std::signal(SIGINT, int_);
    std::signal(SIGTERM, term_);
  }
  InterruptHandlers(const InterruptHandlers&) = delete;
  InterruptHandlers& operator=(const InterruptHandlers&) = delete;

 private:
  void (*int_)(int);
  void (*term_)(int);
};

}  // namespace natmo::cli
