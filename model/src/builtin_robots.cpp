// The built-in robots: robots/*.urdf, embedded at build time by
// cmake/embed_files.cmake into natmo::detail::embedded_robots().
#include <fmt/format.h>

#include <map>
#include <string>

#include "natmo/model/robots.hpp"

namespace natmo {
namespace detail {
const std::map<std::string, std::string>& embedded_robots();
}  // namespace detail

namespace {

std::string names_list() {
  std::string out;
  for (const auto& [name, text] : detail::embedded_robots()) {
    out += (out.empty() ? "" : ", ") + name;
  }
  return out;
}

ModelError unknown_robot(const std::string& name) {
  ArmModel probe;
  for (const auto& [builtin, text] : detail::embedded_robots()) {
    probe.frames.push_back({builtin, -1, {}});
  }
  return ModelError(fmt::format(
      "unknown robot '{}' (did you mean '{}'?); built-in robots: {}; or give the path of a .urdf file",
      name, probe.closest_frame_name(name), names_list()));
}

bool looks_like_path(const std::string& name) {
  const std::string suffix = ".urdf";
  return name.find('/') != std::string::npos ||
         (name.size() >= suffix.size() &&
          name.compare(name.size() - suffix.size(), suffix.size(), suffix) ==
              0);
}

}  // namespace

std::vector<std::string> builtin_robot_names() {
  std::vector<std::string> names;
  for (const auto& [name, text] : detail::embedded_robots())
    names.push_back(name);
  return names;
}

bool is_builtin_robot(const std::string& name) {
  return detail::embedded_robots().count(name) > 0;
}

const std::string& builtin_robot_urdf(const std::string& name) {
  const auto& robots = detail::embedded_robots();
  auto it = robots.find(name);
  if (it == robots.end()) throw unknown_robot(name);
  return it->second;
}

std::vector<double> builtin_acceleration_limits(const std::string& name) {
  // Franka's published joint acceleration limits (FCI documentation, "Robot
  // and interface specifications") [rad/s^2]. Universal Robots (UR5e), KUKA
  // (iiwa14) and the Puma 560's sources publish no per-joint figure.
  if (name == "panda" || name == "panda_arm")
    return {15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0};
  return {};
}

void set_acceleration_limits(ArmModel& model,
                             const std::vector<double>& limits) {
  if (limits.empty() || (model.dof() == 0 && limits.size() == 0)) return;
  if (static_cast<int>(limits.size()) != model.dof()) {
    throw ModelError(fmt::format(
        "robot '{}' has {} moving joints, but {} acceleration limits were given",
        model.name, model.dof(), limits.size()));
  }
  for (int j = 0; j < model.dof(); ++j) {
    if (!(limits[j] > 0.0)) {
      throw ModelError(fmt::format(
          "the acceleration limit of joint '{}' must be positive, but is {}",
          model.joints[j].name, limits[j]));
    }
    model.joints[j].acceleration_limit = limits[j];
  }
}

ArmModel builtin_robot(const std::string& name, const std::string& tip) {
  ArmModel model =
      load_urdf_string(builtin_robot_urdf(name),
                       fmt::format("built-in robot '{}'", name), "", tip);
  // The table is for the default chain; a tip nearer the base keeps the
  // first joints of it.
  std::vector<double> limits = builtin_acceleration_limits(name);
  if (static_cast<int>(limits.size()) >= model.dof()) {
    limits.resize(static_cast<std::size_t>(model.dof()));
    set_acceleration_limits(model, limits);
  }
  return model;
}

ArmModel load_robot(const std::string& name_or_path, const std::string& tip) {
  if (is_builtin_robot(name_or_path)) return builtin_robot(name_or_path, tip);
  if (looks_like_path(name_or_path))
    return load_urdf_file(name_or_path, "", tip);
  throw unknown_robot(name_or_path);
}

}  // namespace natmo
