// plan_joint_path: OMPL's geometric planners in the arm's joint space. The
// only translation unit that includes OMPL headers (they are heavy).
//
// Reproducibility: OMPL seeds every ompl::RNG it constructs from one
// process-wide seed generator. RNG::setSeed re-seeds that generator even
// after random numbers were drawn (it only logs that sampling already
// started), so setting the seed right before the space information, the
// planner and the simplifier are built gives them the same RNG seeds on every
// call with the same seed: a single-threaded planner then makes the same
// random choices and returns the same path. (PRM grows its roadmap in a second
// thread; its paths depend on thread timing.) The generator being one for the
// process, plans on two threads at once would interleave their draws (the
// planner's sampler is made inside solve, the simplifier after it), and each
// would get seeds that depend on the other's timing: one plan is made at a
// time, from the seed to the simplified path.
#include <fmt/format.h>

#include <ompl/base/Goal.h>
#include <ompl/base/Planner.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ProjectionEvaluator.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/est/EST.h>
#include <ompl/geometric/planners/fmt/FMT.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/kpiece/BKPIECE1.h>
#include <ompl/geometric/planners/kpiece/KPIECE1.h>
#include <ompl/geometric/planners/kpiece/LBKPIECE1.h>
#include <ompl/geometric/planners/prm/LazyPRM.h>
#include <ompl/geometric/planners/prm/LazyPRMstar.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/prm/PRMstar.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/geometric/planners/rrt/TRRT.h>
#include <ompl/geometric/planners/sbl/SBL.h>
#include <ompl/geometric/planners/stride/STRIDE.h>
#include <ompl/util/Console.h>
#include <ompl/util/Exception.h>
#include <ompl/util/RandomNumbers.h>
#include <pthread.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <string>

#include "natmo/planning/planning.hpp"

// In a leak-checked (AddressSanitizer) build: OMPL's LazyPRM::solve leaks
// the states it clones for its start and goals in the OMPL that Debian ships
// (ompl/ompl#833, fixed upstream by ompl/ompl#909). OMPL is built without
// frame pointers, so the sanitizer's fast unwinder stops at its state
// allocation and the report does not name LazyPRM: the suppression names
// that allocation. natmo holds OMPL states only in ScopedState.
#if defined(__SANITIZE_ADDRESS__)
#define NATMO_LEAK_CHECKED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define NATMO_LEAK_CHECKED 1
#endif
#endif
#if defined(NATMO_LEAK_CHECKED)
// Exported (natmo's symbols are hidden): the sanitizer's runtime looks it up.
extern "C" __attribute__((visibility("default"), used)) const char*
__lsan_default_suppressions() {
  return "leak:ompl::base::RealVectorStateSpace::allocState\n";
}
#endif

namespace natmo {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// The checker is not thread-safe and PRM checks states from two threads:
// one lock (uncontended for every other planner) serialises the calls.
class CheckerValidity : public ob::StateValidityChecker {
 public:
  CheckerValidity(const ob::SpaceInformationPtr& si, CollisionChecker& checker,
                  int dof)
      : ob::StateValidityChecker(si), checker_(checker), dof_(dof) {}

  bool isValid(const ob::State* state) const override {
    const double* values =
        state->as<ob::RealVectorStateSpace::StateType>()->values;
    std::lock_guard<std::mutex> lock(mutex_);
    ++checks_;
    return checker_.valid(Eigen::Map<const Eigen::VectorXd>(values, dof_));
  }
  // How many states were checked (PlannerOptions::check_budget).
  long checks() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return checks_;
  }

 private:
  CollisionChecker& checker_;
  int dof_;
  mutable std::mutex mutex_;
  mutable long checks_ = 0;
};

// The space's own sampler, counting its samples: the lazy planners check few
// states while their roadmap grows without bound, so under a check budget
// their samples are counted too (PlannerOptions::check_budget).
class CountingSampler : public ob::StateSampler {
 public:
  CountingSampler(const ob::StateSpace* space, std::atomic<long>& samples)
      : ob::StateSampler(space),
        sampler_(space->allocDefaultStateSampler()),
        samples_(samples) {}

  void sampleUniform(ob::State* state) override {
    ++samples_;
    sampler_->sampleUniform(state);
  }
  void sampleUniformNear(ob::State* state, const ob::State* near,
                         double distance) override {
    ++samples_;
    sampler_->sampleUniformNear(state, near, distance);
  }
  void sampleGaussian(ob::State* state, const ob::State* mean,
                      double stddev) override {
    ++samples_;
    sampler_->sampleGaussian(state, mean, stddev);
  }

 private:
  ob::StateSamplerPtr sampler_;
  std::atomic<long>& samples_;
};

bool is_lazy(const std::string& name) {
  return name == "lazyprm" || name == "lazyprmstar";
}

// The identity projection of a joint space of at most two joints, for the
// projection-based planners (KPIECE, SBL, STRIDE...): OMPL 1.5.2's own
// RealVectorIdentityProjectionEvaluator resizes a fixed-size Eigen::Ref and
// aborts. Larger spaces keep OMPL's random linear projection.
class IdentityProjection : public ob::ProjectionEvaluator {
 public:
  IdentityProjection(const ob::StateSpace* space,
                     const ob::RealVectorBounds& bounds)
      : ob::ProjectionEvaluator(space),
        dimension_(static_cast<unsigned int>(bounds.low.size())) {
    std::vector<double> cells(dimension_);
    for (unsigned int i = 0; i < dimension_; ++i) {
      cells[i] = (bounds.high[i] - bounds.low[i]) / 20.0;  // OMPL's default
    }
    setBounds(bounds);
    setCellSizes(cells);
  }
  unsigned int getDimension() const override { return dimension_; }
  void project(const ob::State* state,
               Eigen::Ref<Eigen::VectorXd> projection) const override {
    const double* values =
        state->as<ob::RealVectorStateSpace::StateType>()->values;
    for (unsigned int i = 0; i < dimension_; ++i) projection[i] = values[i];
  }

 private:
  unsigned int dimension_;
};

// The planners that improve their path until the time runs out.
bool is_optimizing(const std::string& name) {
  return name == "rrtstar" || name == "informedrrtstar" || name == "bitstar" ||
         name == "prmstar" || name == "lazyprmstar";
}

// Every word of ir::Planner; nullptr for any other.
ob::PlannerPtr make_planner(const std::string& name,
                            const ob::SpaceInformationPtr& si) {
  if (name == "rrtconnect") return std::make_shared<og::RRTConnect>(si);
  if (name == "rrt") return std::make_shared<og::RRT>(si);
  if (name == "rrtstar") return std::make_shared<og::RRTstar>(si);
  if (name == "informedrrtstar")
    return std::make_shared<og::InformedRRTstar>(si);
  if (name == "bitstar") return std::make_shared<og::BITstar>(si);
  if (name == "prm") return std::make_shared<og::PRM>(si);
  if (name == "prmstar") return std::make_shared<og::PRMstar>(si);
  if (name == "lazyprm") return std::make_shared<og::LazyPRM>(si);
  if (name == "lazyprmstar") return std::make_shared<og::LazyPRMstar>(si);
  if (name == "kpiece") return std::make_shared<og::KPIECE1>(si);
  if (name == "bkpiece") return std::make_shared<og::BKPIECE1>(si);
  if (name == "lbkpiece") return std::make_shared<og::LBKPIECE1>(si);
  if (name == "est") return std::make_shared<og::EST>(si);
  if (name == "sbl") return std::make_shared<og::SBL>(si);
  if (name == "stride") return std::make_shared<og::STRIDE>(si);
  if (name == "fmt") return std::make_shared<og::FMT>(si);
  if (name == "trrt") return std::make_shared<og::TRRT>(si);
  return nullptr;
}

struct StackJob {
  const std::function<void()>* work = nullptr;
  std::exception_ptr error;
};

void* run_stack_job(void* arg) {
  auto* job = static_cast<StackJob*>(arg);
  try {
    (*job->work)();
  } catch (...) {
    job->error = std::current_exception();
  }
  return nullptr;
}

std::uint_fast32_t ompl_seed(std::uint64_t seed) {
  // OMPL ignores a seed of 0.
  const auto folded = static_cast<std::uint32_t>(seed ^ (seed >> 32));
  return folded == 0 ? 1u : folded;
}

// Held from OMPL's seed to the simplified path (see the top of the file).
std::mutex& seed_mutex() {
  static std::mutex mutex;
  return mutex;
}

void silence_ompl() {
  static std::once_flag once;
  std::call_once(once, [] {
    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
    ompl::msg::noOutputHandler();
  });
}

PlanResult failure(PlanStatus status, const std::string& planner,
                   std::string message) {
  PlanResult result;
  result.status = status;
  result.planner = planner;
  result.message = std::move(message);
  return result;
}

}  // namespace

void run_with_stack(std::size_t stack_bytes,
                    const std::function<void()>& work) {
  StackJob job;
  job.work = &work;
  pthread_attr_t attributes;
  pthread_t thread;
  bool started = pthread_attr_init(&attributes) == 0;
  if (started) {
    started = pthread_attr_setstacksize(&attributes, stack_bytes) == 0 &&
              pthread_create(&thread, &attributes, run_stack_job, &job) == 0;
    pthread_attr_destroy(&attributes);
  }
  if (started) {
    pthread_join(thread, nullptr);
  } else {
    run_stack_job(&job);  // no thread to be had: this one's stack
  }
  if (job.error) std::rethrow_exception(job.error);
}

PlanResult plan_joint_path(const ArmModel& model, CollisionChecker& checker,
                           const Eigen::VectorXd& start,
                           const std::vector<Eigen::VectorXd>& goals,
                           const PlannerOptions& options) {
  const std::string& name = options.planner;
  const int n = model.dof();
  if (!parse_enum<ir::Planner>(name)) {
    return failure(
        PlanStatus::kUnknownPlanner, name,
        fmt::format("unknown planner '{}'; the planners are: {}", name,
                    fmt::join(enum_names<ir::Planner>(), ", ")));
  }
  if (checker.model().dof() != n) {
    return failure(
        PlanStatus::kError, name,
        fmt::format(
            "the collision checker was made for an arm with {} joints, but this one has {}",
            checker.model().dof(), n));
  }
  if (start.size() != n) {
    return failure(
        PlanStatus::kError, name,
        fmt::format("the start has {} joint values, but the arm has {} joints",
                    start.size(), n));
  }
  if (goals.empty()) {
    return failure(PlanStatus::kGoalInCollision, name,
                   "there is no goal configuration to plan to");
  }
  for (size_t g = 0; g < goals.size(); ++g) {
    if (goals[g].size() != n) {
      return failure(
          PlanStatus::kError, name,
          fmt::format("goal {} has {} joint values, but the arm has {} joints",
                      g + 1, goals[g].size(), n));
    }
  }
  const Contact start_contact = checker.first_contact(start);
  if (start_contact.kind != Contact::Kind::kNone) {
    return failure(PlanStatus::kStartInCollision, name,
                   fmt::format("the start configuration is invalid: {}",
                               checker.describe(start_contact)));
  }
  std::vector<int> valid_goals;
  std::string first_goal_problem;
  for (size_t g = 0; g < goals.size(); ++g) {
    const Contact contact = checker.first_contact(goals[g]);
    if (contact.kind == Contact::Kind::kNone) {
      valid_goals.push_back(static_cast<int>(g));
    } else if (first_goal_problem.empty()) {
      first_goal_problem = checker.describe(contact);
    }
  }
  if (valid_goals.empty()) {
    return failure(
        PlanStatus::kGoalInCollision, name,
        goals.size() == 1
            ? fmt::format("the goal configuration is invalid: {}",
                          first_goal_problem)
            : fmt::format(
                  "all {} goal configurations are invalid (the first: {})",
                  goals.size(), first_goal_problem));
  }

  PlanResult result;
  result.planner = name;
  const Clock::time_point wait_start = Clock::now();
  const std::lock_guard<std::mutex> one_plan_at_a_time(seed_mutex());
  result.wait_time = seconds_since(wait_start);

  silence_ompl();
  // Seed first: every RNG built from here on (space, planner, nearest
  // neighbours, simplifier) draws its seed from this.
  ompl::RNG::setSeed(ompl_seed(options.seed));
  try {
    // Bounds: the joint limits. A joint without limits gets [-pi, pi]
    // around 0, widened to hold the start and the goals.
    auto space = std::make_shared<ob::RealVectorStateSpace>(n);
    ob::RealVectorBounds bounds(n);
    for (int i = 0; i < n; ++i) {
      const Joint& joint = model.joints[i];
      if (joint.has_position_limits()) {
        bounds.setLow(i, joint.lower);
        bounds.setHigh(i, joint.upper);
      } else {
        double low = -M_PI, high = M_PI;
        low = std::min(low, start[i]);
        high = std::max(high, start[i]);
        for (int g : valid_goals) {
          low = std::min(low, goals[g][i]);
          high = std::max(high, goals[g][i]);
        }
        bounds.setLow(i, low);
        bounds.setHigh(i, high);
      }
    }
    space->setBounds(bounds);
    std::atomic<long> samples{0};
    const bool count_samples = options.check_budget > 0 && is_lazy(name);
    if (count_samples) {
      space->setStateSamplerAllocator([&samples](const ob::StateSpace* s) {
        return std::make_shared<CountingSampler>(s, samples);
      });
    }
    if (n <= 2) {
      space->registerDefaultProjection(
          std::make_shared<IdentityProjection>(space.get(), bounds));
    }

    auto si = std::make_shared<ob::SpaceInformation>(space);
    auto validity = std::make_shared<CheckerValidity>(si, checker, n);
    si->setStateValidityChecker(validity);
    // OMPL's resolution is a fraction of the space's extent (its diagonal).
    const double extent = space->getMaximumExtent();
    if (extent > 0.0 && options.resolution > 0.0) {
      si->setStateValidityCheckingResolution(
          std::min(1.0, options.resolution / extent));
    }
    si->setup();

    auto pdef = std::make_shared<ob::ProblemDefinition>(si);
    ob::ScopedState<ob::RealVectorStateSpace> state(space);
    for (int i = 0; i < n; ++i) state[i] = start[i];
    pdef->addStartState(state);
    auto goal_states = std::make_shared<ob::GoalStates>(si);
    for (int g : valid_goals) {
      for (int i = 0; i < n; ++i) state[i] = goals[g][i];
      goal_states->addState(state);
    }
    pdef->setGoal(goal_states);
    // Path length; any path satisfies a planner that does not optimise, so
    // that PRM and LazyPRM return their first path instead of the time.
    auto objective = std::make_shared<ob::PathLengthOptimizationObjective>(si);
    const bool optimizing = is_optimizing(name);
    if (!optimizing) {
      objective->setCostThreshold(
          ob::Cost(std::numeric_limits<double>::infinity()));
    }
    pdef->setOptimizationObjective(objective);

    ob::PlannerPtr planner = make_planner(name, si);
    if (options.range_fraction > 0.0 && planner->params().hasParam("range")) {
      planner->params().setParam(
          "range", fmt::format("{}", options.range_fraction * extent));
    }
    planner->setProblemDefinition(pdef);
    planner->setup();

    const double time = optimizing
                            ? options.time * options.optimizing_time_share
                            : options.time;
    // The check budget ends the solve at the same point on any machine (the
    // time limit depends on its load).
    const long checks_before = checker.checks();
    auto out_of_checks = [&] {
      return options.max_checks > 0 &&
             checker.checks() - checks_before >= options.max_checks;
    };
    const Clock::time_point solve_start = Clock::now();
    const Clock::time_point deadline =
        solve_start + std::chrono::duration_cast<Clock::duration>(
                          std::chrono::duration<double>(time));
    const long budget =
        options.check_budget > 0 && optimizing
            ? std::max(1L, static_cast<long>(options.check_budget *
                                             options.optimizing_time_share))
            : options.check_budget;
    const auto interrupted = [&] {
      return options.interrupt != nullptr && options.interrupt->load();
    };
    // Evaluated by the planner between its steps: a state-check budget
    // (deterministic) replaces the time limit; the collision-check cap
    // (max_checks) holds with either.
    const ob::PlannerTerminationCondition done([&] {
      if (interrupted() || out_of_checks()) return true;
      if (budget > 0) return validity->checks() + samples.load() >= budget;
      return Clock::now() >= deadline;
    });
    ob::PlannerStatus status;
    run_with_stack(kPlannerStackBytes, [&] { status = planner->solve(done); });
    result.planning_time = seconds_since(solve_start);
    result.checks = checker.checks() - checks_before;

    if (status != ob::PlannerStatus::EXACT_SOLUTION && interrupted()) {
      result.status = PlanStatus::kInterrupted;
      result.message = fmt::format("{} was interrupted", name);
      return result;
    }
    if (status == ob::PlannerStatus::TIMEOUT ||
        status == ob::PlannerStatus::APPROXIMATE_SOLUTION) {
      result.status = PlanStatus::kTimeout;
      result.message =
          out_of_checks()
              ? fmt::format("{} found no path within {} collision checks", name,
                            options.max_checks)
          : budget > 0
              ? fmt::format(
                    "{} found no path within its budget of {} state checks",
                    name, budget)
              : fmt::format("{} found no path within {:g} s", name,
                            options.time);
      return result;
    }
    if (status != ob::PlannerStatus::EXACT_SOLUTION) {
      result.status = status == ob::PlannerStatus::INVALID_START
                          ? PlanStatus::kStartInCollision
                      : status == ob::PlannerStatus::INVALID_GOAL
                          ? PlanStatus::kGoalInCollision
                          : PlanStatus::kError;
      result.message =
          fmt::format("{} failed: OMPL reports '{}'", name, status.asString());
      return result;
    }

    auto& path = *pdef->getSolutionPath()->as<og::PathGeometric>();
    if (options.simplify) {
      // Fixed passes (no time-dependent loop) so that the result is
      // reproducible; simplify_time only stops between passes on an
      // overloaded machine.
      const Clock::time_point simplify_start = Clock::now();
      og::PathSimplifier simplifier(si, pdef->getGoal());
      auto over_budget = [&] {
        return seconds_since(simplify_start) > options.simplify_time;
      };
      simplifier.reduceVertices(path);
      if (!over_budget()) simplifier.collapseCloseVertices(path);
      // Trying other goals only pays when there are several.
      const bool goal_region = valid_goals.size() > 1;
      for (int pass = 0; pass < 3 && !over_budget(); ++pass) {
        const bool shorter = simplifier.shortcutPath(path);
        const bool better_goal =
            goal_region && simplifier.findBetterGoal(
                               path, ob::plannerNonTerminatingCondition());
        if (!shorter && !better_goal) break;
      }
      if (!over_budget()) simplifier.reduceVertices(path);
      result.simplify_time = seconds_since(simplify_start);
    }

    result.path.reserve(path.getStateCount());
    for (const ob::State* s : path.getStates()) {
      const double* values =
          s->as<ob::RealVectorStateSpace::StateType>()->values;
      result.path.push_back(Eigen::Map<const Eigen::VectorXd>(values, n));
    }
    // The goal reached: the valid goal nearest to the path's end.
    double best = std::numeric_limits<double>::infinity();
    for (int g : valid_goals) {
      const double d = (goals[g] - result.path.back()).norm();
      if (d < best) {
        best = d;
        result.goal_index = g;
      }
    }
    result.length = path_length(result.path);
    result.status = PlanStatus::kSolved;
  } catch (const ompl::Exception& e) {
    result.status = PlanStatus::kError;
    result.message = fmt::format("{} failed: {}", name, e.what());
  }
  return result;
}

}  // namespace natmo
