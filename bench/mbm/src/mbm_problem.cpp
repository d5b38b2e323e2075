#include "natmo/mbm/mbm_problem.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <set>

#include "natmo/ir/read_file.hpp"

namespace natmo {

namespace fs = std::filesystem;

namespace {

// A map entry by name, or MbmError naming the missing field.
YAML::Node required(const YAML::Node& node, const std::string& key,
                    const std::string& where, const std::string& path) {
  if (!node.IsMap() || !node[key]) {
    throw MbmError(fmt::format("{}: {} has no '{}' field", path, where, key));
  }
  return node[key];
}

double as_number(const YAML::Node& node, const std::string& where,
                 const std::string& path) {
  try {
    return node.as<double>();
  } catch (const YAML::Exception&) {
    throw MbmError(fmt::format("{}: {} is not a number", path, where));
  }
}

std::string as_text(const YAML::Node& node, const std::string& where,
                    const std::string& path) {
  if (!node.IsScalar())
    throw MbmError(fmt::format("{}: {} is not a name", path, where));
  return node.as<std::string>();
}

// "request0042.yaml" -> 42 when `name` is PREFIX + digits + ".yaml".
int problem_number(const std::string& name, const std::string& prefix) {
  constexpr std::string_view kSuffix = ".yaml";
  if (name.size() <= prefix.size() + kSuffix.size()) return -1;
  if (!name.starts_with(prefix) || !name.ends_with(kSuffix)) return -1;
  const std::string digits =
      name.substr(prefix.size(), name.size() - prefix.size() - kSuffix.size());
  if (digits.empty() || digits.size() > 8) return -1;
  for (char c : digits) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return -1;
  }
  return std::stoi(digits);
}

// The request/scene pairs directly inside `folder`.
std::vector<MbmProblemFiles> problems_in(const fs::path& folder) {
  std::vector<MbmProblemFiles> problems;
  std::error_code ec;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder, ec)) {
    if (!entry.is_regular_file()) continue;
    const std::string name = entry.path().filename().string();
    const int number = problem_number(name, "request");
    if (number < 0) continue;
    MbmProblemFiles files;
    files.family = folder.filename().string();
    files.number = number;
    files.request = entry.path().string();
    const fs::path scene =
        folder / ("scene" + name.substr(std::string("request").size()));
    if (!fs::is_regular_file(scene)) {
      throw MbmError(fmt::format(
          "{}: no scene file '{}' next to it (each requestNNNN.yaml needs its sceneNNNN.yaml)",
          files.request, scene.filename().string()));
    }
    files.scene = scene.string();
    problems.push_back(std::move(files));
  }
  std::sort(problems.begin(), problems.end(),
            [](const MbmProblemFiles& a, const MbmProblemFiles& b) {
              return a.number < b.number;
            });
  return problems;
}

}  // namespace

std::string MbmProblemFiles::id() const {
  return fmt::format("{}/{:04d}", family, number);
}

MbmRequest read_mbm_request(const std::string& path) {
  std::string text, why;
  if (!read_regular_file(path, &text, &why)) {
    throw MbmError(
        fmt::format("{}: cannot open the request file: {}", path, why));
  }
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw MbmError(fmt::format("{}:{}:{}: not valid YAML: {}", path,
                               e.mark.line + 1, e.mark.column + 1, e.msg));
  }
  MbmRequest request;

  const YAML::Node state =
      required(required(root, "start_state", "the request", path),
               "joint_state", "start_state", path);
  const YAML::Node names =
      required(state, "name", "start_state.joint_state", path);
  const YAML::Node positions =
      required(state, "position", "start_state.joint_state", path);
  if (!names.IsSequence() || !positions.IsSequence() ||
      names.size() != positions.size()) {
    throw MbmError(fmt::format(
        "{}: start_state.joint_state needs lists 'name' and 'position' of the same length",
        path));
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string where = fmt::format("start_state.joint_state[{}]", i);
    request.start[as_text(names[i], where + ".name", path)] =
        as_number(positions[i], where + ".position", path);
  }

  const YAML::Node goals =
      required(root, "goal_constraints", "the request", path);
  if (!goals.IsSequence() || goals.size() == 0) {
    throw MbmError(fmt::format(
        "{}: goal_constraints is empty (a joint-space goal is needed)", path));
  }
  const YAML::Node joints =
      required(goals[0], "joint_constraints", "goal_constraints[0]", path);
  if (!joints.IsSequence() || joints.size() == 0) {
    throw MbmError(fmt::format(
        "{}: goal_constraints[0].joint_constraints is empty (natmo's benchmark needs a joint-space goal)",
        path));
  }
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const std::string where =
        fmt::format("goal_constraints[0].joint_constraints[{}]", i);
    request.goal[as_text(required(joints[i], "joint_name", where, path),
                         where + ".joint_name", path)] =
        as_number(required(joints[i], "position", where, path),
                  where + ".position", path);
  }
  return request;
}

Eigen::VectorXd mbm_joint_vector(const ArmModel& model,
                                 const std::map<std::string, double>& joints,
                                 const std::string& what,
                                 const std::string& path) {
  Eigen::VectorXd q(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    const auto it = joints.find(model.joints[i].name);
    if (it == joints.end()) {
      throw MbmError(fmt::format("{}: the {} gives no value for joint '{}'",
                                 path, what, model.joints[i].name));
    }
    q[i] = it->second;
  }
  return q;
}

std::vector<MbmProblemFiles> find_mbm_problems(const std::string& dir,
                                               const MbmSelection& selection) {
  const fs::path root(dir);
  if (!fs::is_directory(root)) {
    throw MbmError(fmt::format(
        "'{}' is not a folder (give the folder that holds the problem families, e.g. the unpacked problems/)",
        dir));
  }
  // Families: the sub-folders that hold problems, or the folder itself.
  std::vector<fs::path> folders;
  std::error_code ec;
  for (const fs::directory_entry& entry : fs::directory_iterator(root, ec)) {
    if (entry.is_directory()) folders.push_back(entry.path());
  }
  std::sort(folders.begin(), folders.end());
  std::vector<std::vector<MbmProblemFiles>> families;
  for (const fs::path& folder : folders) {
    std::vector<MbmProblemFiles> problems = problems_in(folder);
    if (!problems.empty()) families.push_back(std::move(problems));
  }
  if (families.empty()) {
    std::vector<MbmProblemFiles> problems =
        problems_in(fs::absolute(root).lexically_normal());
    if (!problems.empty()) families.push_back(std::move(problems));
  }
  if (families.empty()) {
    throw MbmError(fmt::format(
        "'{}' holds no MotionBenchMaker problem (requestNNNN.yaml with sceneNNNN.yaml, in the folder or in one folder per family)",
        dir));
  }

  std::set<std::string> wanted(selection.families.begin(),
                               selection.families.end());
  std::vector<std::string> names;
  for (const auto& family : families) names.push_back(family.front().family);
  for (const std::string& name : wanted) {
    if (std::find(names.begin(), names.end(), name) == names.end()) {
      throw MbmError(
          fmt::format("--family: '{}' has no family '{}'; its families: {}",
                      dir, name, fmt::join(names, ", ")));
    }
  }
  std::vector<MbmProblemFiles> selected;
  for (auto& family : families) {
    if (!wanted.empty() && !wanted.count(family.front().family)) continue;
    const std::size_t count =
        selection.limit < 0
            ? family.size()
            : std::min(family.size(),
                       static_cast<std::size_t>(selection.limit));
    for (std::size_t i = 0; i < count; ++i)
      selected.push_back(std::move(family[i]));
  }
  return selected;
}

}  // namespace natmo
