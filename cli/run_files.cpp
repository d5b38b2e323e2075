#include "run_files.hpp"

#include <cmath>

#include "natmo/model/goals.hpp"
#include "natmo/model/scene_geometry.hpp"
#include "natmo/runtime/expectations.hpp"

namespace natmo::cli {
namespace {

nlohmann::ordered_json vector_json(const Eigen::VectorXd& v) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (double x : v) out.push_back(x);
  return out;
}

nlohmann::ordered_json path_json(const std::vector<Eigen::VectorXd>& path) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (const Eigen::VectorXd& q : path) out.push_back(vector_json(q));
  return out;
}

nlohmann::ordered_json point_json(const Eigen::Vector3d& p) {
  return {p.x(), p.y(), p.z()};
}

// A pose as its translation and its rotation's quaternion [x, y, z, w].
nlohmann::ordered_json pose_json(const Eigen::Isometry3d& pose) {
  const Eigen::Quaterniond r(pose.rotation());
  return {{"translation", point_json(pose.translation())},
          {"quaternion", {r.x(), r.y(), r.z(), r.w()}}};
}

// A limit, null for none (the model's 1e300).
nlohmann::ordered_json limit_json(double v) {
  return std::abs(v) < 1e299 ? nlohmann::ordered_json(v)
                             : nlohmann::ordered_json();
}

// summary.json's "limits": per kind the per-joint peaks, limits (null:
// none) and ratios, the largest ratio and its joint, the control samples
// beyond; and the first violation.
nlohmann::ordered_json limits_json(const ArmModel& model,
                                   const LimitReport& limits) {
  nlohmann::ordered_json j;
  for (const LimitKind kind : enum_values<LimitKind>()) {
    const LimitPeaks& p = limits.of(kind);
    nlohmann::ordered_json joints = nlohmann::ordered_json::array();
    for (Eigen::Index i = 0; i < p.peak.size(); ++i) {
      joints.push_back({{"joint", model.joints[i].name},
                        {"peak", p.peak[i]},
                        {"limit", limit_json(p.limit[i])},
                        {"ratio", p.ratio[i]}});
    }
    j[std::string(to_string(kind))] = {
        {"joints", joints},
        {"max_ratio", p.max_ratio},
        {"max_joint", p.max_joint >= 0 ? nlohmann::ordered_json(
                                             model.joints[p.max_joint].name)
                                       : nlohmann::ordered_json()},
        {"violation_samples", p.violation_samples}};
  }
  j["within"] = limits.within();
  if (limits.first_violation) {
    const LimitViolation& v = *limits.first_violation;
    j["first_violation"] = {{"t", v.t},
                            {"joint", v.joint_name},
                            {"kind", std::string(to_string(v.kind))},
                            {"value", v.value},
                            {"limit", v.limit}};
  } else {
    j["first_violation"] = nullptr;
  }
  return j;
}

}  // namespace

nlohmann::ordered_json vector_list_json(const Eigen::VectorXd& v) {
  return vector_json(v);
}

nlohmann::ordered_json run_limits_json(const ArmModel& model,
                                       const LimitReport& limits) {
  return limits_json(model, limits);
}

nlohmann::ordered_json final_errors_json(const std::vector<GoalError>& goals) {
  nlohmann::ordered_json errors = nlohmann::ordered_json::array();
  for (const GoalError& e : goals) {
    errors.push_back({{"term", e.name},
                      {"kind", std::string(to_string(e.kind))},
                      {"error", e.error},
                      {"tolerance", e.tolerance},
                      {"unit", std::string(e.unit())},
                      {"met", e.met()}});
  }
  return errors;
}

nlohmann::ordered_json adaptation_json(const AdaptationReport& a) {
  auto theta = [](const PayloadParameters& p) {
    return nlohmann::ordered_json{{"mass", p[0]},
                                  {"first_moment", {p[1], p[2], p[3]}}};
  };
  return {{"estimate", theta(a.estimate)},
          {"plant", theta(a.plant)},
          {"estimate_gravity_torque", a.estimate_torque},
          {"plant_gravity_torque", a.plant_torque},
          {"gravity_torque_error", a.torque_error},
          {"gravity_torque_error_relative", a.torque_error_relative}};
}

nlohmann::ordered_json summary_json(const std::string& file,
                                    const ir::Task& task, const ArmModel& model,
                                    const RunResult& r,
                                    const SimulationOptions& sim,
                                    const ReplanOptions& replan,
                                    bool payload_known) {
  nlohmann::ordered_json j;
  j["file"] = file;
  j["task"] = task.name;
  j["robot"] = model.name;
  j["status"] = std::string(to_string(r.status));
  j["end_time"] = r.end_time;
  j["time_to_converge"] = r.time_to_converge
                              ? nlohmann::ordered_json(*r.time_to_converge)
                              : nlohmann::ordered_json();
  j["final_errors"] = final_errors_json(r.final_errors);
  j["limits"] = limits_json(model, r.limits);
  j["final_speed"] = r.final_speed;
  if (r.max_curve_distance >= 0.0) {  // `follow`
    j["max_curve_distance"] = r.max_curve_distance;
    j["max_curve_distance_time"] = r.max_curve_distance_time;
    j["max_curve_speed"] = r.max_curve_speed;
  }
  j["final_q"] = vector_json(r.final_q);
  j["final_qd"] = vector_json(r.final_qd);
  nlohmann::ordered_json events = nlohmann::ordered_json::array();
  for (const StallEvent& s : r.stalls) {
    nlohmann::ordered_json e;
    e["type"] = "stall";
    e["t"] = s.t;
    e["window_start"] = s.window_start;
    e["class"] = std::string(to_string(s.diagnosis.kind));
    const StallDiagnosis& d = s.diagnosis;
    e["reason"] = d.reason;
    e["figures"] = {
        {"potential", d.potential},
        {"goal_gradient_norm", d.goal_gradient_norm},
        {"total_gradient_norm", d.total_gradient_norm},
        {"pull_scale", d.pull_scale},
        {"hessian_min_eigenvalue", d.hessian_min_eigenvalue},
        {"hessian_max_eigenvalue", d.hessian_max_eigenvalue},
        {"goal", d.goal},
        {"jacobian_min_singular_value", d.jacobian_min_singular_value},
        {"jacobian_max_singular_value", d.jacobian_max_singular_value},
        {"task_gradient_norm", d.task_gradient_norm},
        {"pull_ratio", d.pull_ratio},
        {"joint", d.joint_name},
        {"limit_distance", d.limit_distance},
        {"goal_push", d.goal_push}};
    e["q"] = vector_json(s.q);
    events.push_back(e);
  }
  for (const CollisionEvent& c : r.collisions) {
    events.push_back({{"type", "collision"},
                      {"t", c.t},
                      {"end_time", c.end_time},
                      {"link", c.link},
                      {"object", c.object_name},
                      {"depth", c.depth}});
  }
  if (r.divergence) {
    events.push_back({{"type", "divergence"},
                      {"t", r.divergence->t},
                      {"reason", r.divergence->reason},
                      {"q", vector_json(r.divergence->q)},
                      {"qd", vector_json(r.divergence->qd)}});
  }
  j["events"] = events;
  if (task.replan.enabled || !r.replans.empty()) {
    nlohmann::ordered_json replans = nlohmann::ordered_json::array();
    for (const ReplanEvent& p : r.replans) {
      replans.push_back(
          {{"index", p.index},
           {"t", p.t},
           {"cause", std::string(to_string(p.cause))},
           {"planner", std::string(to_string(p.planner))},
           {"plan_status", std::string(to_string(p.status))},
           {"planning_time", p.planning_time},
           {"ik_time", p.ik_time},
           {"simplify_time", p.simplify_time},
           {"ik_solutions", p.ik_solutions},
           {"path_length", p.path_length},
           {"waypoints", p.waypoints},
           {"path", path_json(p.path)},
           {"path_duration", p.path_duration},
           {"corner_deviation", p.corner_deviation},
           {"start_offset", p.start_offset},
           {"outcome",
            p.outcome ? std::string(to_string(*p.outcome)) : std::string()},
           {"end_time", p.end_time >= 0 ? nlohmann::ordered_json(p.end_time)
                                        : nlohmann::ordered_json()},
           {"message", p.message}});
    }
    j["replans"] = replans;
  }
  j["failure"] = r.failure.empty() ? nlohmann::ordered_json()
                                   : nlohmann::ordered_json(r.failure);
  if (r.adaptation) j["adaptation"] = adaptation_json(*r.adaptation);
  j["energy"] = {{"initial", r.energy.initial},
                 {"final", r.energy.final},
                 {"max_increase", r.energy.max_increase},
                 {"max_increase_time", r.energy.max_increase_time},
                 {"max_increase_relative", r.energy.max_increase_relative},
                 {"hold_allowance", r.energy.hold_allowance},
                 {"first_increase", r.energy.first_increase},
                 {"max_excess", r.energy.max_excess},
                 {"gravity_included", r.energy.gravity_included},
                 {"exact", r.energy.exact},
                 {"note", r.energy.note}};
  j["steps"] = r.steps;
  j["control_samples"] = r.control_samples;
  j["saturated_samples"] = r.saturated_samples;
  j["governed_samples"] = r.governed_samples;
  j["stop_hits"] = r.stop_hits;
  j["wall_seconds"] = r.wall_seconds;
  j["real_time_factor"] = r.real_time_factor();
  j["settings"] = {{"duration", sim.duration},
                   {"dt", sim.dt},
                   {"control_period", sim.control_period},
                   {"integrator", std::string(to_string(sim.integrator))},
                   {"seed", sim.seed},
                   {"payload_mass", sim.plant.payload.mass},
                   {"payload_known", payload_known},
                   {"friction", sim.plant.friction},
                   {"encoder_resolution", sim.plant.encoder_resolution},
                   {"velocity_noise", sim.plant.velocity_noise},
                   {"delay", sim.plant.delay},
                   {"joint_stops", sim.plant.joint_stops},
                   {"gravity", std::string(ir::to_string(task.gravity))}};
  if (task.replan.enabled) {
    j["settings"]["replan"] = {
        {"planner", std::string(to_string(task.replan.planner))},
        {"time", task.replan.time},
        {"attempts", task.replan.attempts},
        {"ahead", task.replan.ahead},
        {"limit_fraction", sim.follow.limit_fraction},
        {"tracking_frequency", sim.follow.tracking_frequency},
        {"final_distance", sim.follow.final_distance},
        {"hold_timeout", sim.follow.hold_timeout},
        {"margin", replan.margin},
        {"resolution", replan.resolution},
        {"waypoint_spacing", replan.waypoint_spacing}};
  }
  j["settings"]["goal_influence_cap"] = sim.goal_influence_cap;
  j["settings"]["no_progress_window"] = sim.no_progress_window;
  j["settings"]["slow_progress_window"] = sim.slow_progress_window;
  j["settings"]["slow_progress_fraction"] = sim.slow_progress_fraction;
  return j;
}

namespace {

std::string_view severity_word(compiler::Finding::Severity s) {
  switch (s) {
    case compiler::Finding::Severity::kWarning:
      return "warning";
    case compiler::Finding::Severity::kAdvice:
      return "advice";
    case compiler::Finding::Severity::kNote:
      break;
  }
  return "note";
}

nlohmann::ordered_json robot_json(const ArmModel& model) {
  nlohmann::ordered_json joints = nlohmann::ordered_json::array();
  for (const Joint& joint : model.joints) {
    joints.push_back({{"name", joint.name},
                      {"type", std::string(to_string(joint.type))},
                      {"placement", pose_json(joint.placement)},
                      {"lower", limit_json(joint.lower)},
                      {"upper", limit_json(joint.upper)},
                      {"velocity_limit", limit_json(joint.velocity_limit)},
                      {"effort_limit", limit_json(joint.effort_limit)}});
  }
  nlohmann::ordered_json shapes = nlohmann::ordered_json::array();
  for (const CollisionShape& shape : model.collisions) {
    nlohmann::ordered_json spheres = nlohmann::ordered_json::array();
    for (const CoverSphere& s : sphere_cover(shape)) {
      spheres.push_back(
          {{"center", point_json(s.center)}, {"radius", s.radius}});
    }
    shapes.push_back({{"kind", std::string(to_string(shape.kind))},
                      {"body", shape.body},
                      {"link", shape.link},
                      {"origin", pose_json(shape.origin)},
                      {"radius", shape.radius},
                      {"length", shape.length},
                      {"size", point_json(shape.size)},
                      {"spheres", spheres}});
  }
  nlohmann::ordered_json robot = {{"name", model.name},
                                  {"base_link", model.base_link},
                                  {"tip_link", model.tip_link},
                                  {"joints", joints},
                                  {"shapes", shapes}};
  if (model.tip_frame >= 0) {
    const Frame& tip = model.frames[model.tip_frame];
    robot["tip"] = {{"frame", tip.name},
                    {"body", tip.body},
                    {"placement", pose_json(tip.placement)}};
  }
  return robot;
}

nlohmann::ordered_json goals_json(const ir::Task& task) {
  nlohmann::ordered_json goals = nlohmann::ordered_json::array();
  for (const ir::Term& term : task.terms) {
    if (!is_goal_term(term)) continue;
    nlohmann::ordered_json g = {{"term", term.name}};
    switch (term.map.kind) {
      case ir::MapKind::kJoints:
        g["kind"] = "joints";
        g["joints"] = term.map.joints;
        g["target"] = vector_json(term.potential.target);
        break;
      case ir::MapKind::kPoint:
        g["kind"] = "point";
        g["frame"] = term.map.frame;
        g["target"] = vector_json(term.potential.target);
        break;
      default: {
        const Eigen::Quaterniond r(term.potential.target_rotation);
        g["kind"] = "orientation";
        g["frame"] = term.map.frame;
        g["quaternion"] = {r.x(), r.y(), r.z(), r.w()};
        break;
      }
    }
    goals.push_back(g);
  }
  return goals;
}

}  // namespace

nlohmann::ordered_json scene_json(const ArmModel& model, const ir::Task& task,
                                  const compiler::StabilityReport* analysis) {
  nlohmann::ordered_json objects = nlohmann::ordered_json::array();
  for (const ir::SceneObject& o : task.objects) {
    objects.push_back({{"name", o.name},
                       {"shape", std::string(ir::to_string(o.shape))},
                       {"pose", pose_json(o.pose)},
                       {"radius", o.radius},
                       {"length", o.length},
                       {"size", point_json(o.size)}});
  }
  nlohmann::ordered_json j = {{"format", 1},
                              {"task", task.name},
                              {"robot", robot_json(model)},
                              {"objects", objects},
                              {"goals", goals_json(task)}};
  if (analysis) {
    nlohmann::ordered_json findings = nlohmann::ordered_json::array();
    for (const compiler::Finding& f : analysis->findings) {
      findings.push_back({{"severity", std::string(severity_word(f.severity))},
                          {"id", std::string(ir::to_string(f.id))},
                          {"loc", f.loc.valid() ? f.loc.str() : std::string()},
                          {"message", f.message}});
    }
    j["analysis"] = {
        {"result", std::string(compiler::to_string(analysis->result))},
        {"summary", analysis->summary},
        {"findings", findings}};
  }
  return j;
}

}  // namespace natmo::cli
