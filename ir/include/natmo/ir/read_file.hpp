// Reading an input file: every file natmo reads (task files, imports, URDFs,
// scene files, IR JSON) goes through read_regular_file, so that a FIFO, a
// device or a directory is refused at once instead of blocking forever or
// filling memory.
#pragma once

#include <cstddef>
#include <string>

namespace natmo {

// Larger inputs are refused: no task, URDF or scene file comes near it, and
// /dev/zero-like files would otherwise be read until memory runs out.
inline constexpr std::size_t kMaxInputFileBytes = std::size_t{64} << 20;

// Reads the whole of `path` into *text when it is a regular file of at most
// kMaxInputFileBytes. Otherwise returns false and says why in *error, in
// words that follow "cannot open 'PATH': " (e.g. "it is a directory").
bool read_regular_file(const std::string& path, std::string* text,
                       std::string* error);

}  // namespace natmo
