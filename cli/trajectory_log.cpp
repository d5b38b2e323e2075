#include "trajectory_log.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <iterator>
#include <map>

#include "natmo/model/kinematics.hpp"
#include "natmo/model/scene_geometry.hpp"

namespace natmo::cli {

TermColumns::TermColumns(const ir::Task& task)
    : column_of_object(task.objects.size(), -1) {
  std::map<std::string, int> index;
  auto column = [&](const std::string& name) {
    auto [it, added] = index.emplace(name, static_cast<int>(names.size()));
    if (added) names.push_back(name);
    return it->second;
  };
  for (const ir::Term& term : task.terms) {
    const ir::TaskMap& map = term.map;
    if (map.kind != ir::MapKind::kDistance ||
        term.potential.kind != ir::PotentialKind::kFiras) {
      column_of_term.push_back(column(term.name));
      continue;
    }
    column_of_term.push_back(-1);
    if (map.is_selection() && map.pair_count <= 0) continue;
    for (int k :
         natmo::selected_objects(map, static_cast<int>(task.objects.size()))) {
      if (column_of_object[k] < 0) {
        column_of_object[k] = column("avoid_" + task.objects[k].name);
      }
    }
  }
}

TrajectoryLog::TrajectoryLog(const ArmModel& model, const ir::Task& task,
                             bool estimate)
    : model_(model),
      columns_(task),
      data_(model),
      goals_(model, task),
      column_values_(columns_.names.size()),
      estimate_(estimate) {
  std::string& h = header_;
  h = "t [s]";
  auto joint_columns = [&](const char* quantity, const char* revolute,
                           const char* prismatic) {
    for (const Joint& joint : model.joints) {
      h += fmt::format(
          ",{}:{} [{}]", quantity, joint.name,
          joint.type == JointType::kPrismatic ? prismatic : revolute);
    }
  };
  joint_columns("q", "rad", "m");
  joint_columns("qd", "rad/s", "m/s");
  joint_columns("tau", "N m", "N");
  h += ",potential [J],kinetic [J],energy [J],mode";
  for (const std::string& name : columns_.names)
    h += fmt::format(",term:{} [J]", name);
  if (model.tip_frame >= 0) h += ",tip_x [m],tip_y [m],tip_z [m]";
  for (const GoalError& e : goals_.errors())
    h += fmt::format(",error:{} [{}]", e.name, e.unit());
  if (estimate_)
    h += ",estimate_mass [kg],estimate_mcx [kg m],estimate_mcy [kg m],"
         "estimate_mcz [kg m]";
  h += "\n";
}

void TrajectoryLog::append_row(const Sample& s, std::string& line) {
  auto out = std::back_inserter(line);
  fmt::format_to(out, "{}", s.t);
  for (double v : s.q) fmt::format_to(out, ",{}", v);
  for (double v : s.qd) fmt::format_to(out, ",{}", v);
  for (double v : s.tau) fmt::format_to(out, ",{}", v);
  fmt::format_to(out, ",{},{},{},{}", s.potential, s.kinetic, s.energy, s.mode);
  std::fill(column_values_.begin(), column_values_.end(), 0.0);
  const auto terms = std::min<Eigen::Index>(
      s.term_values.size(),
      static_cast<Eigen::Index>(columns_.column_of_term.size()));
  for (Eigen::Index i = 0; i < terms; ++i) {
    const int column = columns_.column_of_term[i];
    if (column >= 0) column_values_[column] += s.term_values[i];
  }
  const auto objects = std::min<Eigen::Index>(
      s.object_values.size(),
      static_cast<Eigen::Index>(columns_.column_of_object.size()));
  for (Eigen::Index k = 0; k < objects; ++k) {
    const int column = columns_.column_of_object[k];
    if (column >= 0) column_values_[column] += s.object_values[k];
  }
  for (double v : column_values_) fmt::format_to(out, ",{}", v);
  forward_kinematics(model_, data_, s.q);
  if (model_.tip_frame >= 0) {
    const Eigen::Vector3d tip =
        frame_pose(model_, data_, model_.tip_frame).translation();
    fmt::format_to(out, ",{},{},{}", tip.x(), tip.y(), tip.z());
  }
  goals_.update(data_, s.q);
  for (const GoalError& e : goals_.errors())
    fmt::format_to(out, ",{}", e.error);
  if (estimate_) {
    for (int k = 0; k < kPayloadParameters; ++k) {
      fmt::format_to(out, ",{}",
                     s.payload_estimate ? (*s.payload_estimate)[k] : 0.0);
    }
  }
  line.push_back('\n');
}

}  // namespace natmo::cli
