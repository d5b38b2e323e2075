// The IR as stable, diffable text: one construct per line, fixed order,
// numbers to 10 significant digits with round-off below 1e-12 shown as 0
// (the JSON form is the exact one).
#include <fmt/format.h>

#include <cmath>
#include <string>

#include "natmo/ir/ir.hpp"

namespace natmo::ir {

namespace {

std::string num(double v) {
  if (std::abs(v) < 1e-12) v = 0.0;
  if (std::abs(v) >= 1e299) return v > 0 ? "inf" : "-inf";
  return fmt::format("{:.10g}", v);
}

template <class Vec>
std::string vec(const Vec& v) {
  std::string out = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (i) out += ", ";
    out += num(v[i]);
  }
  return out + "]";
}

std::string mat(const Eigen::MatrixXd& m) {
  if (m.size() == 0) return "[]";
  const bool square = m.rows() == m.cols();
  if (square && m.isDiagonal(0.0)) {
    const Eigen::VectorXd d = m.diagonal();
    if ((d.array() == d[0]).all())
      return fmt::format("{} * I{}", num(d[0]), d.size());
    std::string out = "diag(";
    for (Eigen::Index i = 0; i < d.size(); ++i) {
      if (i) out += ", ";
      out += num(d[i]);
    }
    return out + ")";
  }
  std::string out = "[";
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    if (r) out += ", ";
    out += vec(Eigen::VectorXd(m.row(r).transpose()));
  }
  return out + "]";
}

std::string at(const SourceLoc& loc) {
  return loc.valid() ? "  @ " + loc.str() : std::string();
}

// One expectation, every field that its kind uses (the IR, not the source:
// SI numbers, defaults filled in).
std::string expectation_text(const Expectation& e) {
  std::string out = "expect ";
  switch (e.kind) {
    case ExpectKind::kConverged:
      out += fmt::format("converged within {} tolerance {}", num(e.within),
                         num(e.tolerance));
      if (e.angle_tolerance > 0)
        out += fmt::format(" angle_tolerance {}", num(e.angle_tolerance));
      break;
    case ExpectKind::kNoCollision:
      out += "no_collision";
      break;
    case ExpectKind::kStalled:
      out += fmt::format("stalled as {}",
                         e.stall_class ? to_string(*e.stall_class) : "any");
      break;
    case ExpectKind::kEnergyNonincreasing:
      out += "energy_nonincreasing tolerance " +
             (e.tolerance > 0 ? num(e.tolerance) : std::string("default"));
      break;
    case ExpectKind::kReplans:
      out += fmt::format("replans <= {}", e.max_replans);
      break;
    case ExpectKind::kStatus:
      out += fmt::format("status {}", to_string(e.status));
      break;
    case ExpectKind::kFinalQNear:
      out += fmt::format("final_q_near {} tolerance {}", vec(e.q_near),
                         num(e.tolerance));
      break;
    case ExpectKind::kMaxTorque:
      out += "max_torque <= " + num(e.max_torque);
      break;
    case ExpectKind::kTube:
      out += "tube <= " + num(e.max_distance);
      break;
    case ExpectKind::kWithinLimits:
      out += "within_limits";
      break;
    case ExpectKind::kEstimate:
      out += "estimate tolerance " + num(e.tolerance);
      break;
    case ExpectKind::kOutcome:
      out += fmt::format("outcome {}", to_string(e.outcome));
      break;
  }
  if (e.random_starts > 0) {
    out += fmt::format(" from {} random starts{} seed {}", e.random_starts,
                       e.within_limits ? " within limits" : "", e.seed);
  }
  return out;
}

std::string pose(const Eigen::Isometry3d& p) {
  std::string out = "at " + vec(p.translation());
  if (!p.linear().isIdentity(1e-12)) {
    out += " rotation " + mat(p.linear());
  }
  return out;
}

std::string joint_list(const std::vector<int>& joints, int dof) {
  bool all = static_cast<int>(joints.size()) == dof;
  for (int i = 0; all && i < dof; ++i) all = joints[i] == i;
  if (all) return "all";
  std::string out = "[";
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (i) out += ", ";
    out += std::to_string(joints[i]);
  }
  return out + "]";
}

std::string object_text(const SceneObject& o) {
  std::string out =
      fmt::format("{} {} {}", to_string(o.shape), o.name, pose(o.pose));
  switch (o.shape) {
    case ObjectShape::kSphere:
      out += " radius " + num(o.radius);
      break;
    case ObjectShape::kBox:
      out += " size " + vec(o.size);
      break;
    case ObjectShape::kCylinder:
      out += fmt::format(" radius {} length {}", num(o.radius), num(o.length));
      break;
  }
  return out + at(o.loc);
}

std::string index_list(const std::vector<int>& list) {
  std::string out = "[";
  for (std::size_t i = 0; i < list.size(); ++i) {
    out += (i > 0 ? ", " : "") + std::to_string(list[i]);
  }
  return out + "]";
}

// A selection prints what it selects and how many pairs that is, not each
// pair: `avoid scene` on a large arm and scene is thousands of them.
std::string selection_text(const TaskMap& m) {
  const std::string robot =
      m.collision == kAll ? std::string("every collision sphere")
      : m.collision == kListed
          ? "the spheres of collisions " + index_list(m.collisions)
          : fmt::format("collision {}", m.collision);
  const std::string object =
      m.object == kAll ? std::string("every scene object")
      : m.object == kListed
          ? "objects " + index_list(m.objects)
          : fmt::format("object {} (#{})", m.object_name, m.object);
  const std::string count = m.pair_count < 0
                                ? std::string()
                                : fmt::format(": {} pairs", m.pair_count);
  return fmt::format("distance {} to {}{}", robot, object, count);
}

std::string map_text(const TaskMap& m, int dof) {
  switch (m.kind) {
    case MapKind::kJoints:
      return "joints " + joint_list(m.joints, dof);
    case MapKind::kPoint:
      return fmt::format("point frame {} (#{}) body {} point {} offset {}",
                         m.frame, m.frame_index, m.body, vec(m.point),
                         vec(m.offset));
    case MapKind::kOrientation:
      return fmt::format("orientation frame {} (#{}) body {}", m.frame,
                         m.frame_index, m.body);
    case MapKind::kDistance:
      if (m.is_selection()) return selection_text(m);
      return fmt::format(
          "distance collision {} sphere {} on {} (body {}) centre {} radius {} to object {} (#{})",
          m.collision, m.sphere, m.link, m.body, vec(m.point), num(m.radius),
          m.object_name, m.object);
    case MapKind::kExpression:
      return "expression " + to_infix(m.expr, m.expr.root, 10);
  }
  return "?";
}

std::string potential_text(const Potential& p) {
  switch (p.kind) {
    case PotentialKind::kQuadratic:
      if (p.pull_limit.size() > 0) {
        return fmt::format("quadratic target {} stiffness {} pull_limit {}",
                           vec(p.target), mat(p.stiffness), vec(p.pull_limit));
      }
      return fmt::format("quadratic target {} stiffness {}", vec(p.target),
                         mat(p.stiffness));
    case PotentialKind::kFiras:
      return fmt::format("firas eta {} rho0 {}", num(p.eta), num(p.rho0));
    case PotentialKind::kBarrier:
      return fmt::format("barrier margin {} gain {} lower {} upper {}",
                         num(p.margin), num(p.gain), vec(p.lower),
                         vec(p.upper));
    case PotentialKind::kOrientation:
      return fmt::format("orientation stiffness {} target {}",
                         mat(p.rotation_stiffness), mat(p.target_rotation));
    case PotentialKind::kExpression:
      return "expression (phi = y)";
    case PotentialKind::kCurve:
      // The samples follow from the points (natmo::sample_curve); their
      // count, the length and the radius say what was sampled.
      return fmt::format(
          "curve stiffness {} pull {} points {} samples {} length {} radius {} end {}",
          num(p.tube_stiffness), num(p.pull), mat(p.curve_points),
          p.curve.rows(),
          num(p.curve_arc.size() > 0 ? p.curve_arc[p.curve_arc.size() - 1]
                                     : 0.0),
          num(p.curve_radius), vec(p.target));
  }
  return "?";
}

void task_text(const Task& task, int dof, bool with_objects, std::string& out) {
  out += fmt::format("task {}{}\n", task.name, at(task.loc));
  if (!task.scene.empty()) {
    out += fmt::format("  scene {} ({} objects)\n", task.scene,
                       task.objects.size());
    // A whole program lists the objects once, under its scenes.
    for (std::size_t i = 0; with_objects && i < task.objects.size(); ++i) {
      out += "    " + object_text(task.objects[i]) + "\n";
    }
  }
  out += "  start " + vec(task.start) + "\n";
  for (const Term& term : task.terms) {
    out += fmt::format("  term {} weight {} from {}{}\n", term.name,
                       num(term.weight), term.statement, at(term.loc));
    out += "    map " + map_text(term.map, dof) + "\n";
    if (term.map.kind == MapKind::kExpression) {
      const Expr& e = term.map.expr;
      for (std::size_t i = 0; i < term.map.inputs.size(); ++i) {
        out += fmt::format("      input {}: {}\n", i,
                           map_text(term.map.inputs[i], dof));
      }
      for (std::size_t v = 0; v < e.vars.size(); ++v) {
        out += fmt::format("      var {} = input {} [{}]", e.vars[v].name,
                           e.vars[v].input, e.vars[v].component);
        if (v < e.gradient.size()) {
          out += fmt::format("  d/d{} = {}", e.vars[v].name,
                             to_infix(e, e.gradient[v], 10));
        }
        out += "\n";
      }
      out += fmt::format("      dag {} nodes{}\n", e.nodes.size(),
                         e.uses_non_smooth() ? " (non-smooth)" : "");
    }
    out += "    potential " + potential_text(term.potential) + "\n";
  }
  out += "  damping " + mat(task.damping) + at(task.damping_loc) + "\n";
  if (!task.speed_profile.empty()) {
    const SpeedProfile& sp = task.speed_profile;
    out += fmt::format(
        "  speed_profile term {} speed {} deceleration {} approach {} brake_limit {} rate {}\n",
        sp.term, vec(sp.speed), vec(sp.deceleration), vec(sp.approach),
        vec(sp.brake_limit), num(sp.rate));
  }
  out += fmt::format("  gravity {}\n", to_string(task.gravity));
  if (task.gravity == GravityMode::kAdaptive) {
    const GravityAdaptation& a = task.adaptation;
    out += fmt::format(
        "  adaptation rate {} position_gain {} mass_bound {} com_bound {} identification_rate {}{}\n",
        num(a.rate), num(a.position_gain), num(a.mass_bound), num(a.com_bound),
        num(a.identification_rate), at(a.loc));
  }
  if (task.plant_payload) {
    const PlantPayload& payload = *task.plant_payload;
    out += fmt::format("  plant payload mass {} com {} inertia {}{}\n",
                       num(payload.mass), vec(payload.com),
                       mat(payload.inertia), at(payload.loc));
  }
  if (task.plant_stops) out += "  plant stops" + at(*task.plant_stops) + "\n";
  if (task.plant_friction) {
    out += "  plant friction" + at(*task.plant_friction) + "\n";
  }
  if (task.effort_limits.size() > 0 &&
      (task.effort_limits.array() < 1e299).any()) {
    out += "  effort limits " + vec(task.effort_limits) + "\n";
  }
  out += fmt::format("  stall velocity {} window {} progress {}\n",
                     num(task.stall.velocity), num(task.stall.window),
                     num(task.stall.progress));
  if (task.replan.enabled) {
    out += fmt::format("  on stall replan{} planner {} time {} attempts {}{}\n",
                       task.replan.ahead ? " ahead" : "",
                       to_string(task.replan.planner), num(task.replan.time),
                       task.replan.attempts, at(task.replan.loc));
  }
  if (task.on_limit != LimitAction::kStop) {
    out += fmt::format("  on limit {}{}\n", to_string(task.on_limit),
                       at(task.on_limit_loc));
  }
  for (const Expectation& e : task.expectations) {
    out += "  " + expectation_text(e) + at(e.loc) + "\n";
  }
  for (const std::string& note : task.notes) out += "  note " + note + "\n";
}

}  // namespace

std::string to_text(const Task& task) {
  std::string out;
  task_text(task, static_cast<int>(task.start.size()), true, out);
  return out;
}

std::string to_text(const Program& program) {
  std::string out = "natmo-ir 1\n";
  out += fmt::format("source {}\n", program.source);
  const RobotRef& r = program.robot;
  out +=
      fmt::format("robot {} {} tip {} dof {}{}\n", to_string(r.source), r.name,
                  r.tip.empty() ? "(default)" : r.tip, r.dof, at(r.loc));
  if (!r.joint_names.empty()) {
    out += "  joints";
    for (const std::string& j : r.joint_names) out += " " + j;
    out += "\n";
  }
  if (!r.base_pose.isApprox(Eigen::Isometry3d::Identity(), 0.0)) {
    out += "  base " + pose(r.base_pose) + "\n";
  }
  if (!r.acceleration_limits.empty()) {
    out += "  acceleration";
    for (double a : r.acceleration_limits) {
      out += ' ';
      out += num(a);
    }
    out += "\n";
  }
  if (r.dh) {
    out += fmt::format("  dh {} ({} rows)\n", to_string(r.dh->convention),
                       r.dh->rows.size());
    for (const DhRow& row : r.dh->rows) {
      out += fmt::format(
          "    {} a {} alpha {} d {} theta {} mass {} limits [{}, {}]\n",
          to_string(row.type), num(row.a), num(row.alpha), num(row.d),
          num(row.theta), num(row.inertial.mass), num(row.lower),
          num(row.upper));
    }
  }
  for (const Scene& scene : program.scenes) {
    out += fmt::format("scene {} ({} objects){}\n", scene.name,
                       scene.objects.size(), at(scene.loc));
    for (const SceneObject& o : scene.objects) {
      out += "  " + object_text(o) + "\n";
    }
  }
  for (const Task& task : program.tasks) {
    task_text(task, r.dof, false, out);
  }
  auto target = [](int index) {
    return index == kNextStep      ? std::string("next")
           : index == kEndSequence ? std::string("end")
                                   : fmt::format("step {}", index);
  };
  for (const Sequence& sequence : program.sequences) {
    out += fmt::format("sequence {} ({} steps){}\n", sequence.name,
                       sequence.steps.size(), at(sequence.loc));
    for (std::size_t i = 0; i < sequence.steps.size(); ++i) {
      const Step& step = sequence.steps[i];
      out += fmt::format("  step {} {} task {}", i, step.name, step.task);
      if (step.grasp) {
        out +=
            fmt::format(" grasp mass {} com {} inertia {}{}",
                        num(step.grasp->mass), vec(step.grasp->com),
                        mat(step.grasp->inertia), step.known ? " known" : "");
      }
      if (step.release) out += " release";
      out += fmt::format(" until {} time {}", to_string(step.until),
                         num(step.time));
      if (step.stall_class)
        out += fmt::format(" as {}", to_string(*step.stall_class));
      out +=
          fmt::format(" then {} else {}{}\n", target(step.next),
                      step.on_failure == kEndSequence ? std::string("stop")
                                                      : target(step.on_failure),
                      at(step.loc));
    }
    for (const Expectation& e : sequence.expectations) {
      out += "  " + expectation_text(e) +
             (e.step >= 0 ? fmt::format(" in step {}", e.step) : "") +
             at(e.loc) + "\n";
    }
  }
  return out;
}

}  // namespace natmo::ir
