// The sweep engine: see sweep.hpp for the rules.
#include "natmo/runtime/sweep.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>

#include "natmo/model/arm_data.hpp"
#include "natmo/model/goals.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/runtime/expectations.hpp"
#include "natmo/runtime/law.hpp"

namespace natmo {
namespace {

constexpr detail::EnumEntry<SweepOutcome> kSweepOutcomeEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {SweepOutcome::name, text},
#include "natmo/runtime/enums/sweep_outcome.def"
#undef NATMO_ENUM_ENTRY
};
constexpr detail::EnumEntry<SweepSampler> kSweepSamplerEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {SweepSampler::name, text},
#include "natmo/runtime/enums/sweep_sampler.def"
#undef NATMO_ENUM_ENTRY
};
constexpr detail::EnumEntry<StartRegion> kStartRegionEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {StartRegion::name, text},
#include "natmo/runtime/enums/start_region.def"
#undef NATMO_ENUM_ENTRY
};
constexpr detail::EnumEntry<TargetRegion> kTargetRegionEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {TargetRegion::name, text},
#include "natmo/runtime/enums/target_region.def"
#undef NATMO_ENUM_ENTRY
};

constexpr int kPrimes[64] = {
    2,   3,   5,   7,   11,  13,  17,  19,  23,  29,  31,  37,  41,
    43,  47,  53,  59,  61,  67,  71,  73,  79,  83,  89,  97,  101,
    103, 107, 109, 113, 127, 131, 137, 139, 149, 151, 157, 163, 167,
    173, 179, 181, 191, 193, 197, 199, 211, 223, 227, 229, 233, 239,
    241, 251, 257, 263, 269, 271, 277, 281, 283, 293, 307, 311};

// [0, 1) from the top 53 bits: the same on every platform, unlike
// std::uniform_real_distribution.
double unit_double(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

// The interval one start coordinate is drawn from.
void start_range(const ArmModel& model, const ir::Task& task,
                 const SweepSpace& space, int j, double* lower, double* upper) {
  const Joint& joint = model.joints[static_cast<std::size_t>(j)];
  const double start = task.start.size() == model.dof() ? task.start[j] : 0.0;
  const bool limited = joint.lower > -1e299 && joint.upper < 1e299;
  if (space.starts == StartRegion::kLimits && limited) {
    *lower = joint.lower;
    *upper = joint.upper;
  } else if (space.starts == StartRegion::kLimits &&
             joint.type == JointType::kRevolute) {
    *lower = std::max(joint.lower, -M_PI);
    *upper = std::min(joint.upper, M_PI);
  } else {
    *lower = start - space.start_radius;
    *upper = start + space.start_radius;
  }
}

Eigen::VectorXd start_from(const ArmModel& model, const ir::Task& task,
                           const SweepSpace& space,
                           const Eigen::VectorXd& unit) {
  const int dof = model.dof();
  if (space.starts == StartRegion::kTask) return task.start;
  Eigen::VectorXd q(dof);
  for (int j = 0; j < dof; ++j) {
    double lower = 0.0, upper = 0.0;
    start_range(model, task, space, j, &lower, &upper);
    const Joint& joint = model.joints[static_cast<std::size_t>(j)];
    q[j] =
        std::clamp(lower + (upper - lower) * unit[j], joint.lower, joint.upper);
  }
  return q;
}

int target_dimension(const SweepSpace& space) {
  switch (space.targets) {
    case TargetRegion::kNone:
      return 0;
    case TargetRegion::kBox:
    case TargetRegion::kGrid:
      return static_cast<int>((space.half_width.array() > 0.0).count());
    case TargetRegion::kSphere:
      return 2;
    case TargetRegion::kCircle:
      return 1;
  }
  return 0;
}

Eigen::Vector3d target_offset(const SweepSpace& space, std::uint64_t index,
                              const Eigen::Vector3d& unit) {
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  switch (space.targets) {
    case TargetRegion::kNone:
      break;
    case TargetRegion::kBox:
      offset =
          space.half_width.cwiseProduct((2.0 * unit.array() - 1.0).matrix());
      break;
    case TargetRegion::kGrid: {
      // Node `index` (modulo the node count), the first axis fastest.
      const std::uint64_t nodes = static_cast<std::uint64_t>(space.grid_nodes);
      std::uint64_t rest = index;
      for (int a = 0; a < 3; ++a) {
        if (space.half_width[a] <= 0.0) continue;
        const double k = static_cast<double>(rest % nodes);
        rest /= nodes;
        offset[a] =
            space.half_width[a] *
            (nodes > 1 ? 2.0 * k / static_cast<double>(nodes - 1) - 1.0 : 0.0);
      }
      break;
    }
    case TargetRegion::kSphere: {
      const double z = 1.0 - 2.0 * unit[0];
      const double phi = 2.0 * M_PI * unit[1];
      const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
      offset = space.radius *
               Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), z);
      break;
    }
    case TargetRegion::kCircle: {
      const double phi = 2.0 * M_PI * unit[0];
      offset = space.radius * Eigen::Vector3d(std::cos(phi), std::sin(phi), 0);
      break;
    }
  }
  return offset;
}

// Parses "TERM.PROPERTY"; the term's index or -1.
int term_named(const ir::Task& task, std::string_view name) {
  for (std::size_t i = 0; i < task.terms.size(); ++i)
    if (task.terms[i].name == name) return static_cast<int>(i);
  return -1;
}

Eigen::MatrixXd gain_matrix(std::string_view name, const Eigen::VectorXd& v,
                            Eigen::Index size, std::string_view what) {
  if (v.size() == 1) return v[0] * Eigen::MatrixXd::Identity(size, size);
  if (v.size() == size) return v.asDiagonal();
  throw SweepError(
      fmt::format("{}: {} values given, but {} has {}; give one value, or {}",
                  name, v.size(), what, size, size));
}

double one_value(std::string_view name, const Eigen::VectorXd& v) {
  if (v.size() != 1)
    throw SweepError(
        fmt::format("{}: {} values given; it takes one", name, v.size()));
  return v[0];
}

void set_stiffness(std::string_view name, ir::Term& term,
                   const Eigen::VectorXd& v) {
  if (term.potential.kind == ir::PotentialKind::kOrientation) {
    term.potential.rotation_stiffness =
        gain_matrix(name, v, 3, "an orientation goal's stiffness");
  } else if (term.potential.kind == ir::PotentialKind::kCurve) {
    term.potential.tube_stiffness = one_value(name, v);
  } else if (term.potential.kind == ir::PotentialKind::kQuadratic) {
    term.potential.stiffness =
        gain_matrix(name, v, term.potential.stiffness.rows(),
                    fmt::format("the stiffness of goal {}", term.name));
  } else {
    throw SweepError(fmt::format("{}: term {} has no stiffness (it is {})",
                                 name, term.name,
                                 to_string(term.potential.kind)));
  }
}

void set_term_property(ir::Term& term, std::string_view name,
                       std::string_view property, const Eigen::VectorXd& v) {
  ir::Potential& p = term.potential;
  if (property == "stiffness") {
    set_stiffness(name, term, v);
  } else if (property == "weight") {
    term.weight = one_value(name, v);
  } else if (property == "gain" && p.kind == ir::PotentialKind::kFiras) {
    p.eta = one_value(name, v);
  } else if (property == "gain" && p.kind == ir::PotentialKind::kBarrier) {
    p.gain = one_value(name, v);
  } else if (property == "influence" && p.kind == ir::PotentialKind::kFiras) {
    p.rho0 = one_value(name, v);
  } else if (property == "margin" && p.kind == ir::PotentialKind::kBarrier) {
    p.margin = one_value(name, v);
  } else {
    throw SweepError(
        fmt::format("{}: term {} ({}) has no property '{}'; it has weight{}",
                    name, term.name, to_string(p.kind), property,
                    p.kind == ir::PotentialKind::kFiras ? ", gain, influence"
                    : p.kind == ir::PotentialKind::kBarrier ? ", gain, margin"
                    : p.kind == ir::PotentialKind::kQuadratic ||
                            p.kind == ir::PotentialKind::kOrientation ||
                            p.kind == ir::PotentialKind::kCurve
                        ? ", stiffness"
                        : ""));
  }
}

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

}  // namespace

NATMO_DEFINE_ENUM_FUNCTIONS(SweepOutcome, kSweepOutcomeEntries)
NATMO_DEFINE_ENUM_FUNCTIONS(SweepSampler, kSweepSamplerEntries)
NATMO_DEFINE_ENUM_FUNCTIONS(StartRegion, kStartRegionEntries)
NATMO_DEFINE_ENUM_FUNCTIONS(TargetRegion, kTargetRegionEntries)

bool is_stall(SweepOutcome outcome) {
  switch (outcome) {
    case SweepOutcome::kStalledLocalMinimum:
    case SweepOutcome::kStalledSaddle:
    case SweepOutcome::kStalledSingularity:
    case SweepOutcome::kStalledJointLimit:
    case SweepOutcome::kStalledPlantMismatch:
    case SweepOutcome::kStalledUnclassified:
      return true;
    default:
      return false;
  }
}

SweepOutcome sweep_outcome(const RunResult& r) {
  switch (r.status) {
    case RunStatus::kConverged:
      return SweepOutcome::kConverged;
    case RunStatus::kStalled: {
      const StallClass kind = r.stalls.empty() ? StallClass::kUnclassified
                                               : r.stalls.back().diagnosis.kind;
      switch (kind) {
        case StallClass::kLocalMinimum:
          return SweepOutcome::kStalledLocalMinimum;
        case StallClass::kSaddle:
          return SweepOutcome::kStalledSaddle;
        case StallClass::kSingularity:
          return SweepOutcome::kStalledSingularity;
        case StallClass::kJointLimit:
          return SweepOutcome::kStalledJointLimit;
        case StallClass::kPlantMismatch:
          return SweepOutcome::kStalledPlantMismatch;
        default:
          return SweepOutcome::kStalledUnclassified;
      }
    }
    case RunStatus::kCollided:
      return SweepOutcome::kCollided;
    case RunStatus::kTimeout:
      return SweepOutcome::kTimeout;
    case RunStatus::kDiverged:
      return SweepOutcome::kDiverged;
    case RunStatus::kLimitExceeded:
      return SweepOutcome::kLimitExceeded;
    case RunStatus::kInterrupted:
      return SweepOutcome::kNotRun;
    default:
      return SweepOutcome::kReplanFailed;
  }
}

std::uint64_t sample_seed(std::uint64_t seed, std::uint64_t index) {
  // SplitMix64 (Steele, Lea, Flood 2014) of the seed, then of the index.
  auto mix = [](std::uint64_t z) {
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  };
  return mix(mix(seed) ^ index);
}

double radical_inverse(std::uint64_t index, int base) {
  const double inverse_base = 1.0 / base;
  double scale = inverse_base, value = 0.0;
  const std::uint64_t b = static_cast<std::uint64_t>(base);
  while (index > 0) {
    value += static_cast<double>(index % b) * scale;
    index /= b;
    scale *= inverse_base;
  }
  return value;
}

Eigen::VectorXd unit_point(SweepSampler sampler, std::uint64_t seed,
                           std::uint64_t index, int dim) {
  if (dim < 0 || dim > 64)
    throw SweepError(
        fmt::format("a sweep samples at most 64 coordinates, "
                    "not {}",
                    dim));
  Eigen::VectorXd u(dim);
  if (sampler == SweepSampler::kUniform) {
    std::mt19937_64 rng(sample_seed(seed, index));
    for (int d = 0; d < dim; ++d) u[d] = unit_double(rng);
    return u;
  }
  // Halton from index 1 (index 0 is the origin), rotated by one seeded
  // offset per coordinate so that seeds give different point sets.
  std::mt19937_64 shift(sample_seed(seed, ~std::uint64_t{0}));
  for (int d = 0; d < dim; ++d) {
    const double x =
        radical_inverse(index + 1, kPrimes[d]) + unit_double(shift);
    u[d] = x - std::floor(x);
  }
  return u;
}

int point_goal_term(const ir::Task& task, std::string_view name) {
  int found = -1, count = 0;
  std::string names;
  for (std::size_t i = 0; i < task.terms.size(); ++i) {
    const ir::Term& t = task.terms[i];
    if (!is_goal_term(t) || t.map.kind != ir::MapKind::kPoint) continue;
    names += (names.empty() ? "" : ", ") + t.name;
    ++count;
    if (name.empty() || t.name == name) found = static_cast<int>(i);
  }
  if (!name.empty() && found < 0) {
    throw SweepError(fmt::format(
        "--target-goal: task {} has no point goal named '{}'{}", task.name,
        name, names.empty() ? "" : " (its point goals: " + names + ")"));
  }
  if (name.empty() && count != 1) {
    throw SweepError(
        count == 0
            ? fmt::format(
                  "--targets: task {} has no point goal (`goal FRAME at [x, y, z]`) to move",
                  task.name)
            : fmt::format(
                  "--targets: task {} has {} point goals ({}); name one with --target-goal",
                  task.name, count, names));
  }
  return found;
}

double target_measure(const SweepSpace& space, int* dimension) {
  const int d = target_dimension(space);
  if (dimension) *dimension = d;
  switch (space.targets) {
    case TargetRegion::kNone:
      return 0.0;
    case TargetRegion::kBox:
    case TargetRegion::kGrid: {
      double volume = 1.0;
      for (int a = 0; a < 3; ++a)
        if (space.half_width[a] > 0.0) volume *= 2.0 * space.half_width[a];
      return volume;
    }
    case TargetRegion::kSphere:
      return 4.0 * M_PI * space.radius * space.radius;
    case TargetRegion::kCircle:
      return 2.0 * M_PI * space.radius;
  }
  return 0.0;
}

SweepDraw draw_sample(const ArmModel& model, const ir::Task& task,
                      const SweepSpace& space, std::uint64_t index) {
  const int dof = model.dof();
  const bool velocity = space.initial_speed > 0.0;
  const int dim = dof + (velocity ? dof : 0) + 3;
  const Eigen::VectorXd u = unit_point(space.sampler, space.seed, index, dim);
  SweepDraw draw;
  draw.start = start_from(model, task, space, u.head(dof));
  if (velocity) {
    draw.velocity =
        (space.initial_speed * (2.0 * u.segment(dof, dof).array() - 1.0))
            .matrix();
  }
  if (space.targets != TargetRegion::kNone && space.target_term >= 0) {
    const ir::Term& goal =
        task.terms.at(static_cast<std::size_t>(space.target_term));
    draw.target = Eigen::Vector3d(goal.potential.target.head<3>()) +
                  target_offset(space, index, u.tail<3>());
  }
  // Starts in collision: drawn again from the sample's own stream (after
  // the uniform sampler's own coordinates), so the sample stays a function
  // of (seed, index).
  if (space.starts == StartRegion::kTask) return draw;
  std::mt19937_64 rng(sample_seed(space.seed, index));
  if (space.sampler == SweepSampler::kUniform) rng.discard(dim);
  Eigen::VectorXd again(dof);
  while (penetrates_scene(model, task.objects, draw.start)) {
    if (draw.redraws >= space.max_redraws) {
      draw.clear = false;
      break;
    }
    ++draw.redraws;
    for (int j = 0; j < dof; ++j) again[j] = unit_double(rng);
    draw.start = start_from(model, task, space, again);
  }
  return draw;
}

std::vector<std::string> task_property_names(const ir::Task& task) {
  std::vector<std::string> names = {"damping", "stiffness", "stall.velocity",
                                    "stall.window", "stall.progress"};
  for (const ir::Term& t : task.terms) {
    names.push_back(t.name + ".weight");
    switch (t.potential.kind) {
      case ir::PotentialKind::kQuadratic:
      case ir::PotentialKind::kOrientation:
      case ir::PotentialKind::kCurve:
        names.push_back(t.name + ".stiffness");
        break;
      case ir::PotentialKind::kFiras:
        names.push_back(t.name + ".gain");
        names.push_back(t.name + ".influence");
        break;
      case ir::PotentialKind::kBarrier:
        names.push_back(t.name + ".gain");
        names.push_back(t.name + ".margin");
        break;
      default:
        break;
    }
  }
  return names;
}

void set_task_property(const ArmModel& model, ir::Task& task,
                       std::string_view name, const Eigen::VectorXd& value) {
  if (!value.allFinite())
    throw SweepError(fmt::format("{}: every value must be finite", name));
  // Gains, distances and the stall settings are positive (K2 and K1
  // positive definite, as the theorems need); a weight may be 0 (term off).
  const bool weight =
      name.size() >= 7 && name.substr(name.size() - 7) == ".weight";
  if (weight ? (value.array() < 0.0).any() : (value.array() <= 0.0).any())
    throw SweepError(fmt::format("{}: every value must be {}", name,
                                 weight ? ">= 0" : "positive"));
  const std::size_t dot = name.find('.');
  if (name == "damping") {
    task.damping = gain_matrix(name, value, model.dof(),
                               fmt::format("{} (joints)", model.name));
  } else if (name == "stiffness") {
    int goals = 0;
    for (ir::Term& t : task.terms) {
      if (!is_goal_term(t)) continue;
      set_stiffness(name, t, value);
      ++goals;
    }
    if (goals == 0)
      throw SweepError(
          fmt::format("stiffness: task {} has no goal", task.name));
  } else if (name == "stall.velocity") {
    task.stall.velocity = one_value(name, value);
  } else if (name == "stall.window") {
    task.stall.window = one_value(name, value);
  } else if (name == "stall.progress") {
    task.stall.progress = one_value(name, value);
  } else if (dot != std::string_view::npos &&
             term_named(task, name.substr(0, dot)) >= 0) {
    set_term_property(task.terms[static_cast<std::size_t>(
                          term_named(task, name.substr(0, dot)))],
                      name, name.substr(dot + 1), value);
  } else {
    std::string names;
    for (const std::string& n : task_property_names(task))
      names += (names.empty() ? "" : ", ") + n;
    throw SweepError(
        fmt::format("'{}' is not a property of task {}; it has: {}", name,
                    task.name, names));
  }
  // What the runtime relies on (SPD gains, positive distances).
  ir::Program program;
  program.tasks.push_back(task);
  program.robot.dof = model.dof();
  for (const std::string& problem : ir::validate(program)) {
    throw SweepError(fmt::format(
        "{} = {}: {}", name,
        fmt::join(value.data(), value.data() + value.size(), ";"), problem));
  }
}

std::vector<std::vector<int>> sweep_cells(const std::vector<SweepAxis>& axes,
                                          bool paired) {
  std::vector<std::vector<int>> cells;
  if (axes.empty()) return {{}};
  if (paired) {
    for (const SweepAxis& a : axes) {
      if (a.values.size() != axes.front().values.size())
        throw SweepError(fmt::format(
            "--design paired: {} has {} values but {} has {}; give every axis as many",
            a.name, a.values.size(), axes.front().name,
            axes.front().values.size()));
    }
    for (std::size_t i = 0; i < axes.front().values.size(); ++i)
      cells.emplace_back(axes.size(), static_cast<int>(i));
    return cells;
  }
  std::vector<int> level(axes.size(), 0);
  while (true) {
    cells.push_back(level);
    int a = static_cast<int>(axes.size()) - 1;
    for (; a >= 0; --a) {
      const std::size_t k = static_cast<std::size_t>(a);
      if (++level[k] < static_cast<int>(axes[k].values.size())) break;
      level[k] = 0;
    }
    if (a < 0) break;
  }
  return cells;
}

SweepRecord run_sample(const ArmModel& model, const ir::Task& task,
                       const SweepSpace& space,
                       const SimulationOptions& simulation, int cell,
                       std::uint64_t index) {
  SweepRecord record;
  record.cell = cell;
  record.index = static_cast<std::int64_t>(index);
  record.draw = draw_sample(model, task, space, index);
  if (!record.draw.clear) {
    record.error = fmt::format("no start clear of the scene in {} draws",
                               record.draw.redraws + 1);
    return record;
  }
  // The simulator keeps a reference to its task: a copy with this sample.
  ir::Task sampled = task;
  sampled.start = record.draw.start;
  if (record.draw.target) {
    sampled.terms[static_cast<std::size_t>(space.target_term)]
        .potential.target = *record.draw.target;
  }
  SimulationOptions options = simulation;
  options.initial_velocity = record.draw.velocity;
  options.log_every = 0;
  RunResult result;
  try {
    Simulator simulator(model, sampled, options);
    result = simulator.run();
  } catch (const SimulationError& e) {
    record.error = e.what();
    return record;
  } catch (const LawError& e) {
    record.error = e.what();
    return record;
  }
  record.outcome = sweep_outcome(result);
  record.status = result.status;
  record.end_time = result.end_time;
  record.time_to_goal = result.time_to_converge;
  record.final_q = result.final_q;
  record.beyond_limits = !result.limits.within();
  for (const GoalError& e : result.final_errors)
    record.final_error =
        std::max(record.final_error, e.error / std::max(e.tolerance, 1e-300));
  ArmData data(model);
  forward_kinematics(model, data, result.final_q);
  int term = space.target_term;
  for (std::size_t i = 0; term < 0 && i < sampled.terms.size(); ++i)
    if (is_goal_term(sampled.terms[i]) &&
        sampled.terms[i].map.kind == ir::MapKind::kPoint)
      term = static_cast<int>(i);
  record.final_point =
      term >= 0
          ? map_point(sampled.terms[static_cast<std::size_t>(term)].map, data)
          : Eigen::Vector3d(
                frame_pose(model, data, model.tip_frame).translation());
  return record;
}

Interval wilson_interval(long k, long n, double z) {
  if (n <= 0) return {0.0, 1.0};
  const double nn = static_cast<double>(n);
  const double p = static_cast<double>(k) / nn;
  const double z2 = z * z;
  const double centre = (p + z2 / (2 * nn)) / (1 + z2 / nn);
  const double half =
      z * std::sqrt(p * (1 - p) / nn + z2 / (4 * nn * nn)) / (1 + z2 / nn);
  // Exact at the ends (k = 0: the lower bound is 0, k = n: the upper is 1).
  return {k == 0 ? 0.0 : std::max(0.0, centre - half),
          k == n ? 1.0 : std::min(1.0, centre + half)};
}

bool intervals_narrower(const std::vector<long>& counts, long n,
                        double precision) {
  // Outcomes not seen count too: their interval [0, upper] must be narrow.
  const std::size_t kinds = enum_values<SweepOutcome>().size();
  for (std::size_t k = 0; k < kinds; ++k) {
    const Interval w = wilson_interval(k < counts.size() ? counts[k] : 0, n);
    if (!(w.upper - w.lower < precision)) return false;
  }
  return true;
}

long stopping_count(const std::vector<SweepOutcome>& outcomes, long batch,
                    double precision) {
  const long n = static_cast<long>(outcomes.size());
  if (precision <= 0.0 || batch <= 0) return n;
  std::vector<long> counts(enum_values<SweepOutcome>().size(), 0);
  for (long i = 0; i < n; ++i) {
    ++counts[static_cast<std::size_t>(outcomes[static_cast<std::size_t>(i)])];
    const long seen = i + 1;
    if (seen % batch == 0 && intervals_narrower(counts, seen, precision))
      return seen;
  }
  return n;
}

CellSummary summarize_cell(int cell, const std::vector<SweepRecord>& records,
                           double cluster_radius, double region_measure) {
  CellSummary s;
  s.cell = cell;
  s.samples = static_cast<long>(records.size());
  std::map<SweepOutcome, long> counts;
  std::vector<double> times;
  std::vector<const SweepRecord*> stalls;
  for (const SweepRecord& r : records) {
    ++counts[r.outcome];
    if (r.beyond_limits) ++s.beyond_limits;
    if (r.time_to_goal) times.push_back(*r.time_to_goal);
    if (is_stall(r.outcome)) stalls.push_back(&r);
  }
  for (const auto& [outcome, count] : counts) {
    s.shares.push_back(
        {outcome, count,
         static_cast<double>(count) / static_cast<double>(s.samples),
         wilson_interval(count, s.samples)});
  }
  s.stalls = static_cast<long>(stalls.size());
  s.stall_interval = wilson_interval(s.stalls, s.samples);
  if (s.samples > 0) {
    s.stall_measure =
        region_measure * static_cast<double>(s.stalls) / s.samples;
    s.stall_measure_interval = {region_measure * s.stall_interval.lower,
                                region_measure * s.stall_interval.upper};
  }
  if (!times.empty()) s.median_time_to_goal = median(times);

  // Single linkage over the stall points, in index order (union-find).
  const std::size_t m = stalls.size();
  std::vector<std::size_t> parent(m);
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = i + 1; j < m; ++j) {
      const Eigen::VectorXd& a = stalls[i]->final_q;
      const Eigen::VectorXd& b = stalls[j]->final_q;
      if (a.size() != b.size() ||
          (a - b).cwiseAbs().maxCoeff() > cluster_radius)
        continue;
      const std::size_t ra = root(i), rb = root(j);
      if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
    }
  }
  std::map<std::size_t, std::vector<const SweepRecord*>> groups;
  for (std::size_t i = 0; i < m; ++i) groups[root(i)].push_back(stalls[i]);
  for (const auto& [first, members] : groups) {
    StallCluster c;
    c.count = static_cast<long>(members.size());
    c.share = static_cast<double>(c.count) / static_cast<double>(s.samples);
    c.interval = wilson_interval(c.count, s.samples);
    c.first_index = members.front()->index;
    c.q = Eigen::VectorXd::Zero(members.front()->final_q.size());
    std::map<SweepOutcome, long> kinds;
    for (const SweepRecord* r : members) {
      c.q += r->final_q;
      c.point += r->final_point;
      ++kinds[r->outcome];
    }
    c.q /= static_cast<double>(c.count);
    c.point /= static_cast<double>(c.count);
    c.outcome = std::max_element(kinds.begin(), kinds.end(),
                                 [](const auto& a, const auto& b) {
                                   return a.second < b.second;
                                 })
                    ->first;
    s.clusters.push_back(std::move(c));
  }
  std::stable_sort(s.clusters.begin(), s.clusters.end(),
                   [](const StallCluster& a, const StallCluster& b) {
                     return a.count > b.count;
                   });
  return s;
}

std::vector<SweepRecord> finalize_records(std::vector<SweepRecord> records,
                                          int cells, long batch,
                                          double precision) {
  std::sort(records.begin(), records.end(),
            [](const SweepRecord& a, const SweepRecord& b) {
              return a.cell != b.cell ? a.cell < b.cell : a.index < b.index;
            });
  std::vector<SweepRecord> kept;
  std::size_t at = 0;
  for (int cell = 0; cell < cells; ++cell) {
    std::vector<SweepOutcome> outcomes;
    const std::size_t begin = at;
    for (; at < records.size() && records[at].cell == cell; ++at) {
      const std::int64_t expected = static_cast<std::int64_t>(at - begin);
      if (records[at].index != expected) {
        throw SweepError(fmt::format(
            "cell {}: sample {} {} (the results are incomplete or overlap: give every shard once)",
            cell, expected,
            records[at].index > expected
                ? "is missing"
                : fmt::format("appears twice", expected)));
      }
      outcomes.push_back(records[at].outcome);
    }
    const long keep = stopping_count(outcomes, batch, precision);
    for (long i = 0; i < keep; ++i)
      kept.push_back(std::move(records[begin + static_cast<std::size_t>(i)]));
  }
  if (at != records.size())
    throw SweepError(
        fmt::format("a sample of cell {} is beyond the sweep's {} cells",
                    records[at].cell, cells));
  return kept;
}

}  // namespace natmo
