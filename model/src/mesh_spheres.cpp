// Finding mesh files as ROS does, and the on-disk cache of their spheres.
#include <fmt/format.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>

#include "natmo/ir/read_file.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/model/mesh.hpp"

namespace natmo {
namespace {

namespace fs = std::filesystem;

// Changes whenever the fit or the file format changes, so that old entries
// are not read.
constexpr char kCacheVersion[] = "natmo-spheres 1";

std::mutex& settings_mutex() {
  static std::mutex mutex;
  return mutex;
}

MeshSettings& settings_storage() {
  static MeshSettings settings = [] {
    MeshSettings s;
    s.cache_dir = default_sphere_cache_dir();
    return s;
  }();
  return settings;
}

std::vector<std::string> split_path_list(const char* text) {
  std::vector<std::string> out;
  if (text == nullptr) return out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ':')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// The <name> of a package.xml, "" when it has none.
std::string package_xml_name(const fs::path& xml) {
  std::string text, why;
  if (!read_regular_file(xml.string(), &text, &why)) return "";
  const std::size_t open = text.find("<name>");
  if (open == std::string::npos) return "";
  const std::size_t begin = open + 6;
  const std::size_t close = text.find("</name>", begin);
  if (close == std::string::npos) return "";
  std::string name = text.substr(begin, close - begin);
  const auto blank = [](char c) {
    return c == ' ' || c == '\n' || c == '\t' || c == '\r';
  };
  while (!name.empty() && blank(name.back())) name.pop_back();
  while (!name.empty() && blank(name.front())) name.erase(name.begin());
  return name;
}

bool package_matches(const fs::path& folder, const std::string& name) {
  std::error_code error;
  const fs::path xml = folder / "package.xml";
  if (!fs::is_regular_file(xml, error)) return false;
  return folder.filename() == name || package_xml_name(xml) == name;
}

// The packages under a root (folders holding a package.xml, at most six
// levels down, as ROS crawls ROS_PACKAGE_PATH), by <name> and by folder
// name; crawled once per process.
const std::map<std::string, fs::path>& packages_under(const std::string& root) {
  static std::mutex mutex;
  static std::map<std::string, std::map<std::string, fs::path>> crawled;
  const std::lock_guard<std::mutex> lock(mutex);
  auto [it, fresh] = crawled.try_emplace(root);
  if (!fresh) return it->second;
  std::map<std::string, fs::path>& found = it->second;
  std::error_code error;
  auto add = [&](const fs::path& folder) {
    if (!fs::is_regular_file(folder / "package.xml", error)) return false;
    const std::string name = package_xml_name(folder / "package.xml");
    if (!name.empty()) found.try_emplace(name, folder);
    found.try_emplace(folder.filename().string(), folder);
    return true;
  };
  if (!fs::is_directory(root, error)) return found;
  add(fs::path(root));
  fs::recursive_directory_iterator walk(
      root, fs::directory_options::skip_permission_denied, error);
  for (; !error && walk != fs::recursive_directory_iterator();
       walk.increment(error)) {
    const fs::directory_entry& entry = *walk;
    if (!entry.is_directory(error)) continue;
    const std::string leaf = entry.path().filename().string();
    if (leaf.starts_with(".") || walk.depth() >= 6) {
      walk.disable_recursion_pending();
      continue;
    }
    // A package's own folders hold no further packages.
    if (add(entry.path())) walk.disable_recursion_pending();
  }
  return found;
}

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : ":") + item;
  return out.empty() ? "none" : out;
}

std::string hex(std::uint64_t value) { return fmt::format("{:016x}", value); }

fs::path cache_file(const MeshSettings& settings, std::uint64_t key) {
  return fs::path(settings.cache_dir) / (hex(key) + ".spheres");
}

bool cache_enabled(const MeshSettings& settings) {
  return !settings.cache_dir.empty() && settings.cache_dir != "off";
}

std::optional<SphereFit> read_cache(const MeshSettings& settings,
                                    std::uint64_t key) {
  if (!cache_enabled(settings)) return std::nullopt;
  std::ifstream in(cache_file(settings, key));
  if (!in) return std::nullopt;
  std::string header;
  std::getline(in, header);
  if (header != kCacheVersion) return std::nullopt;
  SphereFit fit;
  std::size_t count = 0;
  if (!(in >> fit.tolerance >> fit.samples >> count)) return std::nullopt;
  fit.spheres.resize(count);
  for (FittedSphere& s : fit.spheres) {
    if (!(in >> s.center.x() >> s.center.y() >> s.center.z() >> s.radius))
      return std::nullopt;
  }
  if (fit.spheres.empty()) return std::nullopt;
  return fit;
}

// Written to a temporary name and renamed, so that a reader never sees half
// a file; a cache that cannot be written only costs the next fit.
void write_cache(const MeshSettings& settings, std::uint64_t key,
                 const SphereFit& fit) {
  if (!cache_enabled(settings)) return;
  std::error_code error;
  fs::create_directories(settings.cache_dir, error);
  const fs::path target = cache_file(settings, key);
  const fs::path temporary =
      target.string() + fmt::format(".tmp{}", static_cast<long>(getpid()));
  {
    std::ofstream out(temporary);
    if (!out) return;
    out << kCacheVersion << "\n"
        << fmt::format("{} {} {}\n", fit.tolerance, fit.samples,
                       fit.spheres.size());
    for (const FittedSphere& s : fit.spheres) {
      out << fmt::format("{} {} {} {}\n", s.center.x(), s.center.y(),
                         s.center.z(), s.radius);
    }
    if (!out) return;
  }
  fs::rename(temporary, target, error);
  if (error) fs::remove(temporary, error);
}

std::uint64_t options_key(std::uint64_t key, const SphereFitOptions& fit) {
  key = fnv1a(kCacheVersion, sizeof(kCacheVersion), key);
  key = fnv1a(&fit.tolerance, sizeof(fit.tolerance), key);
  return fnv1a(&fit.budget, sizeof(fit.budget), key);
}

}  // namespace

std::uint64_t fnv1a(const void* data, std::size_t size, std::uint64_t seed) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  std::uint64_t hash = seed;
  for (std::size_t i = 0; i < size; ++i) {
    hash ^= bytes[i];
    hash *= 1099511628211ull;
  }
  return hash;
}

std::string default_sphere_cache_dir() {
  if (const char* dir = std::getenv("NATMO_SPHERE_CACHE"); dir && *dir)
    return dir;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
    return (fs::path(xdg) / "natmo").string();
  if (const char* home = std::getenv("HOME"); home && *home)
    return (fs::path(home) / ".cache" / "natmo").string();
  return "off";
}

MeshSettings mesh_settings() {
  const std::lock_guard<std::mutex> lock(settings_mutex());
  return settings_storage();
}

void set_mesh_settings(MeshSettings settings) {
  const std::lock_guard<std::mutex> lock(settings_mutex());
  settings_storage() = std::move(settings);
}

std::string resolve_mesh_path(const std::string& filename,
                              const std::string& urdf_folder,
                              const MeshSettings& settings) {
  std::error_code error;
  auto existing = [&](const fs::path& path) {
    if (!fs::is_regular_file(path, error)) {
      throw ModelError(fmt::format(
          "mesh '{}' is the file '{}', which does not exist; fix the filename or put the mesh there",
          filename, path.string()));
    }
    return path.lexically_normal().string();
  };
  const std::string package_scheme = "package://";
  const std::string file_scheme = "file://";
  if (filename.starts_with(package_scheme)) {
    const std::string rest = filename.substr(package_scheme.size());
    const std::size_t slash = rest.find('/');
    const std::string name = rest.substr(0, slash);
    const std::string inside =
        slash == std::string::npos ? "" : rest.substr(slash + 1);
    std::vector<std::string> roots = settings.package_path;
    const std::vector<std::string> ros =
        split_path_list(std::getenv("ROS_PACKAGE_PATH"));
    for (const std::string& root : roots) {
      const auto& found = packages_under(root);
      if (auto it = found.find(name); it != found.end())
        return existing(it->second / inside);
    }
    for (const std::string& root : ros) {
      const auto& found = packages_under(root);
      if (auto it = found.find(name); it != found.end())
        return existing(it->second / inside);
    }
    // A description used in place: the package that holds the URDF.
    for (fs::path folder =
             fs::absolute(urdf_folder.empty() ? "." : urdf_folder, error);
         !folder.empty(); folder = folder.parent_path()) {
      if (package_matches(folder, name)) return existing(folder / inside);
      if (folder == folder.parent_path()) break;
    }
    throw ModelError(fmt::format(
        "mesh '{}': no ROS package '{}' (a folder with a package.xml of that <name> or folder name) in --package-path ({}), ROS_PACKAGE_PATH ({}) or above the URDF's folder; give the folder that holds it with --package-path DIR or ROS_PACKAGE_PATH",
        filename, name, joined(roots), joined(ros)));
  }
  if (filename.starts_with(file_scheme))
    return existing(fs::path(filename.substr(file_scheme.size())));
  const fs::path path(filename);
  if (path.is_absolute() || urdf_folder.empty()) return existing(path);
  return existing(fs::path(urdf_folder) / path);
}

SphereFit mesh_file_spheres(const std::string& path,
                            const Eigen::Vector3d& scale,
                            const MeshSettings& settings) {
  std::string bytes, why;
  if (!read_regular_file(path, &bytes, &why)) {
    throw ModelError(fmt::format(
        "cannot read mesh file '{}': {}; check the path", path, why));
  }
  std::uint64_t key = fnv1a(bytes.data(), bytes.size());
  key = fnv1a(scale.data(), 3 * sizeof(double), key);
  key = options_key(key, settings.fit);
  if (std::optional<SphereFit> cached = read_cache(settings, key))
    return *cached;
  SphereFit fit;
  try {
    fit = fit_spheres(read_mesh_file(path, scale), settings.fit);
  } catch (const ModelError& e) {
    throw ModelError(fmt::format("mesh file '{}': {}", path, e.what()));
  }
  write_cache(settings, key, fit);
  return fit;
}

SphereFit mesh_spheres(const TriangleMesh& mesh, const MeshSettings& settings) {
  std::uint64_t key = fnv1a(mesh.vertices.data(),
                            mesh.vertices.size() * sizeof(Eigen::Vector3d));
  key = fnv1a(mesh.triangles.data(),
              mesh.triangles.size() * sizeof(Eigen::Vector3i), key);
  key = options_key(key, settings.fit);
  if (std::optional<SphereFit> cached = read_cache(settings, key))
    return *cached;
  SphereFit fit = fit_spheres(mesh, settings.fit);
  write_cache(settings, key, fit);
  return fit;
}

}  // namespace natmo
