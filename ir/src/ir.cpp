// Small helpers of the IR structs and the invariant check.
#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "natmo/ir/ir.hpp"

namespace natmo::ir {

std::string SourceLoc::str() const {
  if (!valid()) return file.empty() ? "<generated>" : file;
  return fmt::format("{}:{}:{}", file, line, column);
}

namespace {

constexpr detail::EnumEntry<RobotSource> kRobotSourceEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {RobotSource::name, text},
#include "natmo/ir/enums/robot_source.def"
#undef NATMO_ENUM_ENTRY
};

constexpr detail::EnumEntry<ObjectShape> kObjectShapeEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {ObjectShape::name, text},
#include "natmo/ir/enums/object_shape.def"
#undef NATMO_ENUM_ENTRY
};

constexpr detail::EnumEntry<MapKind> kMapKindEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {MapKind::name, text},
#include "natmo/ir/enums/map_kind.def"
#undef NATMO_ENUM_ENTRY
};

constexpr detail::EnumEntry<PotentialKind> kPotentialKindEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {PotentialKind::name, text},
#include "natmo/ir/enums/potential_kind.def"
#undef NATMO_ENUM_ENTRY
};

constexpr detail::EnumEntry<GravityMode> kGravityModeEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {GravityMode::name, text},
#include "natmo/ir/enums/gravity_mode.def"
#undef NATMO_ENUM_ENTRY
};

constexpr detail::EnumEntry<LimitAction> kLimitActionEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {LimitAction::name, text},
#include "natmo/ir/enums/limit_action.def"
#undef NATMO_ENUM_ENTRY
};

constexpr detail::EnumEntry<ExpectKind> kExpectKindEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {ExpectKind::name, text},
#include "natmo/ir/enums/expect_kind.def"
#undef NATMO_ENUM_ENTRY
};

constexpr detail::EnumEntry<StepCriterion> kStepCriterionEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {StepCriterion::name, text},
#include "natmo/ir/enums/step_criterion.def"
#undef NATMO_ENUM_ENTRY
};

constexpr detail::EnumEntry<SequenceOutcome> kSequenceOutcomeEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {SequenceOutcome::name, text},
#include "natmo/ir/enums/sequence_outcome.def"
#undef NATMO_ENUM_ENTRY
};

}  // namespace

NATMO_DEFINE_ENUM_FUNCTIONS(StepCriterion, kStepCriterionEntries)
NATMO_DEFINE_ENUM_FUNCTIONS(SequenceOutcome, kSequenceOutcomeEntries)
NATMO_DEFINE_ENUM_FUNCTIONS(RobotSource, kRobotSourceEntries)
NATMO_DEFINE_ENUM_FUNCTIONS(ObjectShape, kObjectShapeEntries)
NATMO_DEFINE_ENUM_FUNCTIONS(MapKind, kMapKindEntries)
NATMO_DEFINE_ENUM_FUNCTIONS(PotentialKind, kPotentialKindEntries)
NATMO_DEFINE_ENUM_FUNCTIONS(GravityMode, kGravityModeEntries)
NATMO_DEFINE_ENUM_FUNCTIONS(LimitAction, kLimitActionEntries)
NATMO_DEFINE_ENUM_FUNCTIONS(ExpectKind, kExpectKindEntries)

int TaskMap::dim() const {
  switch (kind) {
    case MapKind::kJoints:
      return static_cast<int>(joints.size());
    case MapKind::kPoint:
    case MapKind::kOrientation:
      return 3;
    case MapKind::kDistance:
    case MapKind::kExpression:
      return 1;
  }
  return 0;
}

const Sequence* Program::find_sequence(std::string_view name) const {
  for (const Sequence& sequence : sequences) {
    if (sequence.name == name) return &sequence;
  }
  return nullptr;
}

const Task* Program::find_task(std::string_view name) const {
  for (const Task& task : tasks) {
    if (task.name == name) return &task;
  }
  return nullptr;
}

namespace {

bool is_spd(const Eigen::MatrixXd& m) {
  if (m.rows() != m.cols() || m.rows() == 0) return false;
  if (!m.isApprox(m.transpose(), 1e-12)) return false;
  Eigen::LLT<Eigen::MatrixXd> llt(m);
  return llt.info() == Eigen::Success;
}

// The indices of a list: each at least 0 (and below `limit` when given),
// none twice.
void validate_list(const std::vector<int>& list, int limit, const char* what,
                   const std::string& where, std::vector<std::string>& out) {
  if (list.empty()) out.push_back(fmt::format("{}: lists no {}", where, what));
  for (std::size_t i = 0; i < list.size(); ++i) {
    if (list[i] < 0 || (limit >= 0 && list[i] >= limit)) {
      out.push_back(
          fmt::format("{}: {} {} out of range", where, what, list[i]));
    } else if (std::find(list.begin(), list.begin() + i, list[i]) !=
               list.begin() + i) {
      out.push_back(
          fmt::format("{}: {} {} listed twice", where, what, list[i]));
    }
  }
}

// One pair names its object; a selection its primitives (checked against
// the arm by the runtime) and objects, and has been counted.
void validate_distance(const TaskMap& map, int objects,
                       const std::string& where, bool nested,
                       std::vector<std::string>& out) {
  auto object_index = [&](int object) {
    if (object < 0 || object >= objects) {
      out.push_back(fmt::format("{}: object {} out of range", where, object));
    }
  };
  if (!map.is_selection()) {
    object_index(map.object);
    return;
  }
  if (nested) {
    out.push_back(
        where +
        ": a distance selection cannot be an expression input (only one pair)");
  }
  if (map.collision == kListed) {
    validate_list(map.collisions, -1, "collision", where, out);
  } else if (map.collision != kAll) {
    out.push_back(
        fmt::format("{}: collision {} is not an index, kAll or kListed", where,
                    map.collision));
  }
  if (map.object == kListed) {
    validate_list(map.objects, objects, "object", where, out);
  } else if (map.object != kAll) {
    object_index(map.object);
  }
  if (map.pair_count < 0) {
    out.push_back(
        where + ": pairs not counted (lowered without the avoid_pairs pass?)");
  }
}

void validate_map(const TaskMap& map, int dof, int objects,
                  const std::string& where, bool nested,
                  std::vector<std::string>& out) {
  switch (map.kind) {
    case MapKind::kJoints:
      for (int j : map.joints) {
        if (j < 0 || j >= dof) {
          out.push_back(fmt::format("{}: joint index {} outside 0..{}", where,
                                    j, dof - 1));
        }
      }
      break;
    case MapKind::kPoint:
    case MapKind::kOrientation:
      if (map.frame_index < 0) {
        out.push_back(
            fmt::format("{}: frame '{}' is unresolved", where, map.frame));
      }
      if (map.body < -1 || map.body >= dof) {
        out.push_back(fmt::format("{}: body {} out of range", where, map.body));
      }
      if (nested && map.kind == MapKind::kOrientation) {
        out.push_back(fmt::format(
            "{}: an orientation cannot be an expression input", where));
      }
      break;
    case MapKind::kDistance:
      validate_distance(map, objects, where, nested, out);
      break;
    case MapKind::kExpression: {
      if (nested) {
        out.push_back(fmt::format("{}: nested expression maps", where));
        break;
      }
      const std::string problem = validate(map.expr);
      if (!problem.empty())
        out.push_back(fmt::format("{}: {}", where, problem));
      if (map.expr.empty()) out.push_back(where + ": expression has no root");
      if (map.expr.gradient.size() != map.expr.vars.size()) {
        out.push_back(where + ": expression is not differentiated");
      }
      for (const ExprVar& v : map.expr.vars) {
        if (v.input < 0 || v.input >= static_cast<int>(map.inputs.size())) {
          out.push_back(
              fmt::format("{}: variable {} has no input", where, v.name));
          continue;
        }
        const TaskMap& in = map.inputs[v.input];
        const int dim =
            in.kind == MapKind::kJoints && in.joints.empty() ? dof : in.dim();
        if (v.component < 0 || v.component >= dim) {
          out.push_back(
              fmt::format("{}: variable {} component {} outside its input",
                          where, v.name, v.component));
        }
      }
      for (const TaskMap& in : map.inputs) {
        validate_map(in, dof, objects, where + " input", true, out);
      }
      break;
    }
  }
}

// A distance term with its FIRAS potential that validate would pass.
bool valid_obstacle_pair(const Term& term, int objects) {
  const TaskMap& map = term.map;
  const Potential& p = term.potential;
  return map.kind == MapKind::kDistance && map.collision >= 0 &&
         map.object >= 0 && map.object < objects &&
         p.kind == PotentialKind::kFiras && p.rho0 > 0.0 && p.eta >= 0.0;
}

}  // namespace

std::vector<std::string> validate(const Program& program) {
  std::vector<std::string> out;
  const int dof = program.robot.dof;
  if (dof <= 0) out.push_back("robot: no joints");
  {
    const Eigen::Isometry3d& base = program.robot.base_pose;
    const Eigen::Matrix3d r = base.linear();
    if (!base.matrix().allFinite() ||
        !(r.transpose() * r).isApprox(Eigen::Matrix3d::Identity(), 1e-9) ||
        !(r.determinant() > 0.0)) {
      out.push_back(
          "robot: base_pose is not a rigid transform (finite, with a rotation)");
    }
  }
  for (const Task& task : program.tasks) {
    const std::string t = "task " + task.name;
    if (task.start.size() != dof) {
      out.push_back(fmt::format("{}: start has {} entries, the robot {} joints",
                                t, task.start.size(), dof));
    }
    if (task.damping.rows() != dof || task.damping.cols() != dof) {
      out.push_back(fmt::format("{}: damping is {}x{}, not {}x{}", t,
                                task.damping.rows(), task.damping.cols(), dof,
                                dof));
    }
    if (!task.speed_profile.empty()) {
      const SpeedProfile& sp = task.speed_profile;
      const int terms = static_cast<int>(task.terms.size());
      const bool on_joint_goal =
          sp.term < terms &&
          task.terms[sp.term].potential.kind == PotentialKind::kQuadratic &&
          task.terms[sp.term].map.kind == MapKind::kJoints &&
          task.terms[sp.term].map.dim() == dof;
      if (!on_joint_goal) {
        out.push_back(fmt::format(
            "{}: the speed profile's term {} is not a goal on every joint", t,
            sp.term));
      }
      auto positive = [](const Eigen::VectorXd& v) {
        return v.allFinite() && (v.array() > 0.0).all();
      };
      if (sp.speed.size() != dof || sp.deceleration.size() != dof ||
          sp.approach.size() != dof || sp.brake_limit.size() != dof ||
          !positive(sp.speed) || !positive(sp.deceleration) ||
          !positive(sp.approach) || !positive(sp.brake_limit) ||
          !(sp.rate > 0.0) || !std::isfinite(sp.rate)) {
        out.push_back(fmt::format(
            "{}: the speed profile needs {} positive speeds, decelerations, approach rates and brake limits, and a positive rate",
            t, dof));
      }
    }
    if (task.plant_payload) {
      const PlantPayload& payload = *task.plant_payload;
      if (!(payload.mass > 0.0) || !std::isfinite(payload.mass) ||
          !payload.com.allFinite() || !payload.inertia.allFinite()) {
        out.push_back(fmt::format(
            "{}: plant payload mass {} must be positive and finite, its COM and inertia finite",
            t, payload.mass));
      }
    }
    if (task.gravity == GravityMode::kAdaptive) {
      const GravityAdaptation& a = task.adaptation;
      auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
      if (!positive(a.rate) || !(a.position_gain >= 0.0) ||
          !std::isfinite(a.position_gain) || !positive(a.mass_bound) ||
          !positive(a.com_bound) || !(a.identification_rate >= 0.0) ||
          !std::isfinite(a.identification_rate)) {
        out.push_back(fmt::format(
            "{}: gravity adaptive needs a positive rate, mass and COM bound, and a position gain and identification rate >= 0",
            t));
      }
    }
    if (task.replan.ahead && !task.replan.enabled) {
      out.push_back(t + ": replan ahead without `on stall replan` enabled");
    }
    const int objects = static_cast<int>(task.objects.size());
    for (const Term& term : task.terms) {
      // Obstacle pairs written one by one can be most terms of a task:
      // accept the valid ones without formatting a message prefix for each.
      if (valid_obstacle_pair(term, objects)) continue;
      const std::string where = fmt::format("{} term {}", t, term.name);
      validate_map(term.map, dof, objects, where, false, out);
      const Potential& p = term.potential;
      const int dim = term.map.dim();
      switch (p.kind) {
        case PotentialKind::kQuadratic:
          if (p.target.size() != dim) {
            out.push_back(fmt::format("{}: target has {} entries, map {}",
                                      where, p.target.size(), dim));
          }
          if (p.stiffness.rows() != dim || !is_spd(p.stiffness)) {
            out.push_back(where + ": stiffness is not SPD of the map's size");
          }
          if (p.pull_limit.size() > 0) {
            const bool diagonal =
                p.stiffness.rows() == dim &&
                (p.stiffness -
                 Eigen::MatrixXd(p.stiffness.diagonal().asDiagonal()))
                        .cwiseAbs()
                        .maxCoeff() == 0.0;
            if (term.map.kind != MapKind::kJoints ||
                p.pull_limit.size() != dim || !p.pull_limit.allFinite() ||
                !(p.pull_limit.array() > 0.0).all() || !diagonal) {
              out.push_back(where +
                            ": a pull limit needs a joint map, a diagonal "
                            "stiffness and a positive limit per coordinate");
            }
          }
          break;
        case PotentialKind::kFiras:
          if (!(p.rho0 > 0.0) || !(p.eta >= 0.0)) {
            out.push_back(where + ": FIRAS needs rho0 > 0 and eta >= 0");
          }
          break;
        case PotentialKind::kBarrier:
          if (p.lower.size() != dim || p.upper.size() != dim) {
            out.push_back(where + ": barrier limits differ from the map size");
          }
          if (!(p.margin > 0.0) || !(p.gain >= 0.0)) {
            out.push_back(where + ": barrier needs margin > 0 and gain >= 0");
          }
          break;
        case PotentialKind::kOrientation:
          if (!is_spd(p.rotation_stiffness) ||
              !(p.target_rotation * p.target_rotation.transpose())
                   .isIdentity(1e-9)) {
            out.push_back(
                where + ": orientation needs an SPD stiffness and a rotation");
          }
          break;
        case PotentialKind::kExpression:
          if (term.map.kind != MapKind::kExpression) {
            out.push_back(where +
                          ": expression potential on a non-expression map");
          }
          break;
        case PotentialKind::kCurve: {
          const Eigen::Index m = p.curve.rows();
          bool arc_ok = p.curve_arc.size() == m && m >= 2 &&
                        p.curve_arc.allFinite() && p.curve_arc[0] == 0.0;
          for (Eigen::Index k = 1; arc_ok && k < m; ++k)
            arc_ok = p.curve_arc[k] > p.curve_arc[k - 1];
          if (term.map.kind != MapKind::kPoint || p.target.size() != 3 ||
              p.curve.cols() != 3 || !p.curve.allFinite() || !arc_ok ||
              p.curve_points.cols() != 3 || p.curve_points.rows() < 2) {
            out.push_back(where +
                          ": a curve needs a point map, 2 or more points and "
                          "samples of 3 coordinates with increasing arc "
                          "lengths from 0, and a 3-vector end");
          }
          if (!(p.tube_stiffness > 0.0) || !(p.pull > 0.0) ||
              !std::isfinite(p.tube_stiffness) || !std::isfinite(p.pull) ||
              !(p.curve_radius > 0.0)) {
            out.push_back(where +
                          ": a curve needs a positive stiffness, pull and "
                          "radius");
          }
          break;
        }
      }
    }
  }
  const int task_count = static_cast<int>(program.tasks.size());
  for (const Sequence& sequence : program.sequences) {
    const std::string q = "sequence " + sequence.name;
    const int steps = static_cast<int>(sequence.steps.size());
    if (steps == 0) out.push_back(q + ": no steps");
    for (int i = 0; i < steps; ++i) {
      const Step& step = sequence.steps[static_cast<std::size_t>(i)];
      if (step.task < 0 || step.task >= task_count) {
        out.push_back(fmt::format("{}: step {} names task {} of {}", q, i,
                                  step.task, task_count));
      }
      for (const int target : {step.next, step.on_failure}) {
        if (target != kNextStep && target != kEndSequence &&
            (target <= i || target >= steps)) {
          out.push_back(
              fmt::format("{}: step {} goes on to step {}, not a later step", q,
                          i, target));
        }
      }
      if (step.grasp && !(step.grasp->mass > 0.0)) {
        out.push_back(
            fmt::format("{}: step {} grasps a mass {} that is not positive", q,
                        i, step.grasp->mass));
      }
      if (!(step.time >= 0.0) || !std::isfinite(step.time) ||
          (step.until == StepCriterion::kTime && step.time <= 0.0)) {
        out.push_back(
            fmt::format("{}: step {} has the time {} s", q, i, step.time));
      }
    }
  }
  return out;
}

}  // namespace natmo::ir
