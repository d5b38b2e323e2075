// The Python module `natmo`: compile a task file (or text), run it on the
// simulated arm, or take its law into the user's own loop and update it
// online (scene objects, goals). Values are SI (m, rad, N m, s), as in the
// IR. docs/api.md has the API with examples.
//
// Lifetimes: a Program owns the compilation, the IR and the arm model; a Law
// and a Model keep the Program's data alive, so that the C++ references
// natmo::Law holds (model, task) stay valid as long as Python holds either.
#include <fmt/format.h>
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "natmo/compiler/driver.hpp"
#include "natmo/compiler/lower.hpp"
#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_data.hpp"
#include "natmo/model/dynamics.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/planning/replan.hpp"
#include "natmo/runtime/expectations.hpp"
#include "natmo/runtime/law.hpp"
#include "natmo/runtime/simulation.hpp"

namespace py = pybind11;

namespace natmo::python {
namespace {

using Vector = Eigen::Ref<const Eigen::VectorXd>;
using Matrix = Eigen::Ref<const Eigen::MatrixXd>;

// ---- Errors ----

// A compilation with errors: the rendered text and, per error, (file, line,
// column, message). Raised in Python as natmo.CompileError.
struct CompileFailure {
  std::string text;
  std::vector<std::tuple<std::string, int, int, std::string>> diagnostics;
};

py::handle& compile_error_type() {
  static py::handle type;
  return type;
}

// (file, line, column, message) of each diagnostic of `severity`.
// A diagnostic without a place (a file that cannot be read) is given
// `unplaced_file`.
std::vector<std::tuple<std::string, int, int, std::string>> diagnostics_of(
    const compiler::Compilation& c, compiler::Severity severity,
    const std::string& unplaced_file) {
  std::vector<std::tuple<std::string, int, int, std::string>> out;
  for (const compiler::Diagnostic& d : c.diags.diagnostics()) {
    if (d.severity != severity) continue;
    const ast::SourceLoc& at = d.range.begin;
    const std::string file =
        at.file >= 0 ? c.sources.file(at.file).name : unplaced_file;
    out.emplace_back(file, at.line, at.column, d.message);
  }
  return out;
}

[[noreturn]] void throw_value_error(const std::string& message) {
  throw py::value_error(message);
}

void check_size(const char* what, Eigen::Index size, Eigen::Index expected) {
  if (size != expected) {
    throw_value_error(
        fmt::format("{} has {} values, expected {}", what, size, expected));
  }
}

void check_finite(const char* what, const Vector& v) {
  if (!v.allFinite()) throw_value_error(fmt::format("{} is not finite", what));
}

// An array-like argument (numpy array, list, nested lists) as a matrix; a
// vector is one column. TypeError for anything else.
Eigen::MatrixXd as_matrix(const py::handle& value, const std::string& what) {
  try {
    return py::cast<Eigen::MatrixXd>(value);
  } catch (const py::cast_error&) {
    throw py::type_error(fmt::format(
        "{}: expected numbers in an array or a list, not {}", what,
        py::str(py::type::of(value).attr("__name__")).cast<std::string>()));
  }
}

// ---- Program ----

struct ProgramData {
  std::unique_ptr<compiler::Compilation> compilation;
  ir::Program program;
  std::shared_ptr<const ArmModel> arm;
  std::vector<std::tuple<std::string, int, int, std::string>> warnings;

  std::vector<std::string> task_names() const {
    std::vector<std::string> names;
    for (const ir::Task& task : program.tasks) names.push_back(task.name);
    return names;
  }
  // `name`, or the only task when none is given. KeyError for an unknown
  // task, ValueError when there are several to choose from.
  const ir::Task& task(const std::optional<std::string>& name) const {
    const std::vector<std::string> names = task_names();
    if (names.empty()) {
      throw_value_error(fmt::format("'{}' defines no task", program.source));
    }
    if (!name) {
      if (names.size() != 1) {
        throw_value_error(
            fmt::format("'{}' defines {} tasks ({}): choose one with task=NAME",
                        program.source, names.size(), fmt::join(names, ", ")));
      }
      return program.tasks.front();
    }
    const ir::Task* task = program.find_task(*name);
    if (!task) {
      throw py::key_error(fmt::format("'{}' has no task '{}'; its tasks: {}",
                                      program.source, *name,
                                      fmt::join(names, ", ")));
    }
    return *task;
  }
  const ArmModel& moving_arm() const {
    if (arm->dof() == 0) {
      throw_value_error(fmt::format(
          "robot '{}' has no moving joint between its base '{}' and its tip '{}'",
          arm->name, arm->base_link, arm->tip_link));
    }
    return *arm;
  }
};

std::shared_ptr<ProgramData> compile(const std::string& source,
                                     const std::optional<std::string>& name,
                                     bool is_file) {
  auto data = std::make_shared<ProgramData>();
  data->compilation =
      is_file ? compiler::load_file(source)
              : compiler::load_string(name.value_or("<string>"), source);
  compiler::Compilation& c = *data->compilation;
  const std::string file = is_file ? source : name.value_or("<string>");
  compiler::check_if_parsed(c);
  if (c.diags.has_errors()) {
    throw CompileFailure{c.diags.render(),
                         diagnostics_of(c, compiler::Severity::kError, file)};
  }
  if (!c.arm) {
    throw CompileFailure{
        "the task names no robot (add `use robot NAME`)",
        {{file, 0, 0, "the task names no robot (add `use robot NAME`)"}}};
  }
  try {
    data->program = compiler::lower(c, {});
  } catch (const compiler::LowerError& e) {
    throw CompileFailure{
        e.what(), {{e.loc().file, e.loc().line, e.loc().column, e.message()}}};
  }
  data->arm = c.arm;
  data->warnings = diagnostics_of(c, compiler::Severity::kWarning, file);
  return data;
}

// natmo.compile's argument: a path (str or os.PathLike) of an existing file,
// or a str ending in .natmo without a newline (a file that is then reported
// missing), else task text.
std::shared_ptr<ProgramData> compile_object(
    const py::object& source, const std::optional<std::string>& name) {
  const py::module_ os = py::module_::import("os");
  if (py::isinstance(source, os.attr("PathLike"))) {
    return compile(py::str(os.attr("fspath")(source)), name, true);
  }
  if (!py::isinstance<py::str>(source)) {
    throw py::type_error(
        "natmo.compile takes a path (str or os.PathLike) or the task text (str)");
  }
  const std::string text = source.cast<std::string>();
  const bool one_line = text.find('\n') == std::string::npos;
  std::error_code ec;
  const bool is_file = one_line && (text.ends_with(".natmo") ||
                                    std::filesystem::is_regular_file(text, ec));
  return compile(text, name, is_file);
}

// ---- Model ----

// The arm's kinematics and dynamics, for checking results and for a plant
// the user steps. Holds its own workspace: not for use from several threads
// at once.
class Model {
 public:
  explicit Model(std::shared_ptr<const ProgramData> program)
      : program_(std::move(program)),
        arm_(*program_->arm),
        data_(arm_),
        jacobian_(6, arm_.dof()) {}

  const ArmModel& arm() const { return arm_; }
  int dof() const { return arm_.dof(); }

  void check_q(const Vector& q) const {
    check_size("q", q.size(), dof());
    check_finite("q", q);
  }
  void check_state(const Vector& q, const Vector& qd) const {
    check_q(q);
    check_size("qd", qd.size(), dof());
    check_finite("qd", qd);
  }

  Eigen::Matrix4d frame_pose(const Vector& q, const std::string& frame) {
    check_q(q);
    forward_kinematics(arm_, data_, q);
    return natmo::frame_pose(arm_, data_, frame_index(frame)).matrix();
  }
  Eigen::MatrixXd jacobian(const Vector& q, const std::string& frame) {
    check_q(q);
    forward_kinematics(arm_, data_, q);
    frame_jacobian(arm_, data_, frame_index(frame), jacobian_);
    return jacobian_;
  }
  Eigen::VectorXd gravity(const Vector& q) {
    check_q(q);
    return natmo::gravity(arm_, data_, q);
  }
  Eigen::MatrixXd mass_matrix(const Vector& q) {
    check_q(q);
    return natmo::mass_matrix(arm_, data_, q);
  }
  Eigen::VectorXd coriolis(const Vector& q, const Vector& qd) {
    check_state(q, qd);
    return natmo::coriolis(arm_, data_, q, qd);
  }
  Eigen::VectorXd forward_dynamics(const Vector& q, const Vector& qd,
                                   const Vector& tau) {
    check_state(q, qd);
    check_size("tau", tau.size(), dof());
    check_finite("tau", tau);
    return natmo::forward_dynamics(arm_, data_, q, qd, tau);
  }
  // One RK4 step of the rigid-body dynamics under a torque held over dt:
  // natmo's plant without friction, payload or hard stops.
  std::pair<Eigen::VectorXd, Eigen::VectorXd> step(const Vector& q,
                                                   const Vector& qd,
                                                   const Vector& tau,
                                                   double dt) {
    check_state(q, qd);
    check_size("tau", tau.size(), dof());
    check_finite("tau", tau);
    if (!(dt > 0.0) || !std::isfinite(dt))
      throw_value_error(fmt::format("dt must be positive, not {}", dt));
    auto accel = [&](const Eigen::VectorXd& x, const Eigen::VectorXd& v) {
      return Eigen::VectorXd(natmo::forward_dynamics(arm_, data_, x, v, tau));
    };
    const Eigen::VectorXd q0 = q, v0 = qd;
    const Eigen::VectorXd a1 = accel(q0, v0);
    const Eigen::VectorXd v2 = v0 + 0.5 * dt * a1;
    const Eigen::VectorXd a2 = accel(q0 + 0.5 * dt * v0, v2);
    const Eigen::VectorXd v3 = v0 + 0.5 * dt * a2;
    const Eigen::VectorXd a3 = accel(q0 + 0.5 * dt * v2, v3);
    const Eigen::VectorXd v4 = v0 + dt * a3;
    const Eigen::VectorXd a4 = accel(q0 + dt * v3, v4);
    return {q0 + dt / 6.0 * (v0 + 2.0 * v2 + 2.0 * v3 + v4),
            v0 + dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)};
  }

  std::vector<std::string> joint_names() const {
    std::vector<std::string> names;
    for (const Joint& joint : arm_.joints) names.push_back(joint.name);
    return names;
  }
  Eigen::VectorXd joint_values(double Joint::*field) const {
    Eigen::VectorXd v(dof());
    for (int i = 0; i < dof(); ++i) v[i] = arm_.joints[i].*field;
    return v;
  }
  std::vector<std::string> frame_names() const {
    std::vector<std::string> names;
    for (const Frame& frame : arm_.frames) names.push_back(frame.name);
    return names;
  }

 private:
  // The frame named `frame`; "" or "tip" is the model's tip.
  int frame_index(const std::string& frame) const {
    if (frame.empty() || frame == "tip") return arm_.tip_frame;
    for (int f = 0; f < static_cast<int>(arm_.frames.size()); ++f) {
      if (arm_.frames[f].name == frame) return f;
    }
    throw py::key_error(
        fmt::format("robot '{}' has no frame '{}'; its frames: {}", arm_.name,
                    frame, fmt::join(frame_names(), ", ")));
  }

  std::shared_ptr<const ProgramData> program_;
  const ArmModel& arm_;
  ArmData data_;
  Eigen::MatrixXd jacobian_;
};

// ---- Law ----

// A rotation from a 3x3 matrix or a unit quaternion (x, y, z, w).
Eigen::Matrix3d rotation_from(const py::object& value, const char* what) {
  const Eigen::MatrixXd m = as_matrix(value, what);
  if (m.rows() == 3 && m.cols() == 3) return m;
  if (m.size() == 4) {
    const Eigen::Map<const Eigen::Vector4d> xyzw(m.data());
    if (!xyzw.allFinite() || std::abs(xyzw.norm() - 1.0) > 1e-6) {
      throw_value_error(fmt::format(
          "{}: a quaternion (x, y, z, w) must be finite with norm 1 (to 1e-6), not {}",
          what, xyzw.norm()));
    }
    return Eigen::Quaterniond(xyzw[3], xyzw[0], xyzw[1], xyzw[2])
        .normalized()
        .toRotationMatrix();
  }
  throw_value_error(fmt::format(
      "{}: a rotation is a 3x3 matrix or a quaternion (x, y, z, w), not {}x{} values",
      what, m.rows(), m.cols()));
}

class PyLaw {
 public:
  PyLaw(std::shared_ptr<const ProgramData> program, const ir::Task& task,
        double control_period, double governor_fraction)
      : program_(std::move(program)),
        task_(task),
        law_(program_->moving_arm(), task),
        model_(std::make_shared<Model>(program_)) {
    if (task.on_limit == ir::LimitAction::kGovern)
      law_.govern_limits(control_period, governor_fraction);
  }

  int dof() const { return law_.dof(); }

  py::array_t<double> torque(const Vector& q, const Vector& qd) {
    model_->check_state(q, qd);
    const Eigen::VectorXd& tau = law_.torque(q, qd);
    py::array_t<double> out(tau.size());
    std::copy(tau.data(), tau.data() + tau.size(), out.mutable_data());
    return out;
  }
  double potential(const Vector& q) {
    model_->check_q(q);
    return law_.evaluate(q);
  }
  Eigen::VectorXd gradient(const Vector& q) {
    model_->check_q(q);
    law_.evaluate(q);
    return law_.gradient();
  }

  // pose: a 4x4 homogeneous matrix, (x, y, z, qx, qy, qz, qw), or (x, y, z)
  // keeping the object's rotation.
  void set_object_pose(const std::string& name, const py::object& value) {
    const int k = object(name);
    Eigen::Isometry3d pose = law_.objects()[k].pose;
    const Eigen::MatrixXd m = as_matrix(value, "the pose of '" + name + "'");
    if (m.rows() == 4 && m.cols() == 4) {
      if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() >
          1e-12) {
        throw_value_error(fmt::format(
            "the pose of '{}': a 4x4 pose's last row must be [0, 0, 0, 1]",
            name));
      }
      pose.linear() = m.topLeftCorner<3, 3>();
      pose.translation() = m.topRightCorner<3, 1>();
    } else if (m.size() == 7) {
      const Eigen::Map<const Eigen::VectorXd> v(m.data(), 7);
      pose.translation() = v.head<3>();
      pose.linear() =
          rotation_from(py::cast(Eigen::VectorXd(v.tail<4>())), name.c_str());
    } else if (m.size() == 3) {
      pose.translation() = Eigen::Map<const Eigen::Vector3d>(m.data());
    } else {
      throw_value_error(fmt::format(
          "the pose of '{}' is a 4x4 matrix, (x, y, z, qx, qy, qz, qw) or (x, y, z) [m], not {}x{} values",
          name, m.rows(), m.cols()));
    }
    law_.set_object_pose(k, pose);
  }
  Eigen::Matrix4d object_pose(const std::string& name) const {
    return law_.objects()[object(name)].pose.matrix();
  }

  // value: a joint goal's values, a point goal's point, an orientation
  // goal's rotation; stiffness: a number (times the identity), the
  // diagonal, or the matrix.
  void set_goal(const std::string& name, const py::object& value,
                const py::object& stiffness) {
    const int t = goal(name);
    const ir::Term& term = task_.terms[t];
    if (!value.is_none()) {
      if (term.map.kind == ir::MapKind::kOrientation) {
        law_.set_goal_rotation(t, rotation_from(value, name.c_str()));
      } else {
        law_.set_goal_target(t, as_matrix(value, name).reshaped());
      }
    }
    if (!stiffness.is_none()) {
      const int size = static_cast<int>(law_.goal_target(t).size());
      const int n = size == 9 ? 3 : size;
      Eigen::MatrixXd k;
      if (py::isinstance<py::float_>(stiffness) ||
          py::isinstance<py::int_>(stiffness)) {
        k = stiffness.cast<double>() * Eigen::MatrixXd::Identity(n, n);
      } else {
        const Eigen::MatrixXd m =
            as_matrix(stiffness, "the stiffness of '" + name + "'");
        if (m.rows() == 1 || m.cols() == 1) {
          k = Eigen::VectorXd(m.reshaped()).asDiagonal();
        } else {
          k = m;
        }
      }
      law_.set_goal_stiffness(t, k);
    }
  }
  py::object goal_value(const std::string& name) const {
    const int t = goal(name);
    const Eigen::VectorXd v = law_.goal_target(t);
    if (task_.terms[t].map.kind == ir::MapKind::kOrientation)
      return py::cast(Eigen::Matrix3d(v.reshaped(3, 3)));
    return py::cast(v);
  }

  std::vector<std::string> term_names() const {
    std::vector<std::string> names;
    for (const ir::Term& term : task_.terms) names.push_back(term.name);
    return names;
  }
  std::vector<std::string> goal_names() const {
    std::vector<std::string> names;
    for (const ir::Term& term : task_.terms) {
      if (is_settable_goal(term)) names.push_back(term.name);
    }
    return names;
  }
  std::vector<std::string> object_names() const {
    std::vector<std::string> names;
    for (const ir::SceneObject& o : law_.objects()) names.push_back(o.name);
    return names;
  }

  const natmo::Law& law() const { return law_; }
  std::shared_ptr<Model> model() const { return model_; }
  const ir::Task& task() const { return task_; }

 private:
  static bool is_settable_goal(const ir::Term& term) {
    return (term.map.kind == ir::MapKind::kJoints ||
            term.map.kind == ir::MapKind::kPoint ||
            term.map.kind == ir::MapKind::kOrientation) &&
           (term.potential.kind == ir::PotentialKind::kQuadratic ||
            term.potential.kind == ir::PotentialKind::kOrientation);
  }
  int object(const std::string& name) const {
    const int k = law_.object_index(name);
    if (k < 0) {
      throw py::key_error(fmt::format(
          "task '{}' has no scene object '{}'; its objects: {}", task_.name,
          name,
          object_names().empty()
              ? "(none)"
              : fmt::format("{}", fmt::join(object_names(), ", "))));
    }
    return k;
  }
  int goal(const std::string& name) const {
    const int t = law_.term_index(name);
    if (t < 0 || !is_settable_goal(task_.terms[t])) {
      const std::vector<std::string> goals = goal_names();
      throw py::key_error(fmt::format(
          "task '{}' has no goal '{}' to set; its goals: {}", task_.name, name,
          goals.empty() ? "(none)"
                        : fmt::format("{}", fmt::join(goals, ", "))));
    }
    return t;
  }

  std::shared_ptr<const ProgramData> program_;
  const ir::Task& task_;
  natmo::Law law_;
  std::shared_ptr<Model> model_;
};

// ---- Runs ----

// Every control sample the observer is given, for the trajectory arrays.
class Recorder : public RunObserver {
 public:
  explicit Recorder(int dof) : dof_(dof) {}
  void on_sample(const Sample& s) override {
    t.push_back(s.t);
    q.insert(q.end(), s.q.data(), s.q.data() + dof_);
    qd.insert(qd.end(), s.qd.data(), s.qd.data() + dof_);
    tau.insert(tau.end(), s.tau.data(), s.tau.data() + dof_);
    potential.push_back(s.potential);
    energy.push_back(s.energy);
  }
  // Ctrl-C in Python ends the run with KeyboardInterrupt.
  bool interrupt_requested() override {
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    return false;
  }

  int dof_;
  std::vector<double> t, q, qd, tau, potential, energy;
};

py::array_t<double> rows(const std::vector<double>& values, int columns) {
  const py::ssize_t n = static_cast<py::ssize_t>(values.size()) / columns;
  py::array_t<double> out({n, static_cast<py::ssize_t>(columns)});
  std::copy(values.begin(), values.end(), out.mutable_data());
  return out;
}
py::array_t<double> column(const std::vector<double>& values) {
  py::array_t<double> out(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), out.mutable_data());
  return out;
}

std::vector<double> as_list(const Eigen::VectorXd& v) {
  return {v.data(), v.data() + v.size()};
}

py::dict summary(const ProgramData& program, const ir::Task& task,
                 const RunResult& r) {
  py::dict d;
  d["task"] = task.name;
  d["robot"] = program.arm->name;
  d["status"] = std::string(to_string(r.status));
  d["end_time"] = r.end_time;
  d["time_to_converge"] =
      r.time_to_converge ? py::cast(*r.time_to_converge) : py::none();
  py::list errors;
  for (const GoalError& e : r.final_errors) {
    py::dict error;
    error["term"] = e.name;
    error["kind"] = std::string(to_string(e.kind));
    error["error"] = e.error;
    error["tolerance"] = e.tolerance;
    error["unit"] = std::string(e.unit());
    error["met"] = e.met();
    errors.append(error);
  }
  d["final_errors"] = errors;
  d["final_speed"] = r.final_speed;
  d["final_q"] = as_list(r.final_q);
  d["final_qd"] = as_list(r.final_qd);
  py::list stalls, collisions, replans;
  for (const StallEvent& s : r.stalls) {
    py::dict e;
    e["t"] = s.t;
    e["class"] = std::string(to_string(s.diagnosis.kind));
    e["reason"] = s.diagnosis.reason;
    stalls.append(e);
  }
  for (const CollisionEvent& c : r.collisions) {
    py::dict e;
    e["t"] = c.t;
    e["link"] = c.link;
    e["object"] = c.object_name;
    e["depth"] = c.depth;
    collisions.append(e);
  }
  for (const ReplanEvent& p : r.replans) {
    py::dict e;
    e["t"] = p.t;
    e["status"] = std::string(to_string(p.status));
    e["outcome"] =
        p.outcome ? py::cast(std::string(to_string(*p.outcome))) : py::none();
    replans.append(e);
  }
  d["stalls"] = stalls;
  d["collisions"] = collisions;
  d["replans"] = replans;
  d["failure"] = r.failure;
  d["divergence"] = r.divergence ? py::cast(r.divergence->reason) : py::none();
  d["energy"] = py::dict(py::arg("initial") = r.energy.initial,
                         py::arg("final") = r.energy.final,
                         py::arg("max_increase") = r.energy.max_increase);
  d["steps"] = r.steps;
  d["control_samples"] = r.control_samples;
  d["saturated_samples"] = r.saturated_samples;
  d["governed_samples"] = r.governed_samples;
  return d;
}

struct PyRunResult {
  std::string status;
  py::dict summary;
  py::array_t<double> t, q, qd, tau, potential, energy;
};

// natmo run's options, by keyword; an unknown one is a TypeError.
SimulationOptions run_options(const ir::Task& task, const py::kwargs& kwargs) {
  SimulationOptions o;
  o.duration = default_duration(task);
  o.plant.payload = task_payload(task);
  add_task_plant_features(task, o.plant);
  for (const auto& [key_object, value] : kwargs) {
    const std::string key = py::cast<std::string>(key_object);
    try {
      if (key == "duration") {
        o.duration = value.cast<double>();
        if (!(o.duration > 0) || !std::isfinite(o.duration))
          throw_value_error("duration must be positive [s]");
      } else if (key == "dt") {
        o.dt = value.cast<double>();
      } else if (key == "control_period") {
        o.control_period = value.cast<double>();
      } else if (key == "seed") {
        o.seed = value.cast<std::uint64_t>();
      } else if (key == "integrator") {
        const std::string name = value.cast<std::string>();
        const std::optional<Integrator> integrator = parse_integrator(name);
        if (!integrator) {
          throw_value_error(
              fmt::format("integrator: '{}' is not one of rk4, euler", name));
        }
        o.integrator = *integrator;
      } else if (key == "limits") {
        const std::string name = value.cast<std::string>();
        o.on_limit = parse_enum<ir::LimitAction>(name);
        if (!o.on_limit) {
          throw_value_error(fmt::format(
              "limits: '{}' is not one of stop, report, govern", name));
        }
      } else if (key == "goal_influence_cap") {
        o.goal_influence_cap = value.cast<double>();
      } else if (key == "payload") {
        o.plant.payload.mass = value.cast<double>();
        if (!(o.plant.payload.mass >= 0))
          throw_value_error("payload: the mass must be positive [kg]");
      } else if (key == "friction") {
        o.plant.friction = value.cast<bool>();
      } else if (key == "velocity_noise") {
        o.plant.velocity_noise = value.cast<double>();
      } else if (key == "log_every") {
        o.log_every = value.cast<int>();
      } else if (key == "stop_at_convergence") {
        o.stop_at_convergence = value.cast<bool>();
      } else {
        throw py::type_error(fmt::format(
            "run() got an unknown option '{}'; the options: duration, dt, control_period, seed, integrator, limits, goal_influence_cap, payload, friction, velocity_noise, log_every, stop_at_convergence",
            key));
      }
    } catch (const py::cast_error&) {
      throw py::type_error(fmt::format(
          "run(): option '{}' cannot be {}", key,
          py::str(py::type::of(value).attr("__name__")).cast<std::string>()));
    }
  }
  if (const std::string problem =
          control_period_problem(o.control_period, o.dt);
      !problem.empty()) {
    throw_value_error("control_period: " + problem);
  }
  o.replanner = make_replanner();
  return o;
}

PyRunResult run(const ProgramData& program, const ir::Task& task,
                const py::kwargs& kwargs) {
  const ArmModel& arm = program.moving_arm();
  const SimulationOptions options = run_options(task, kwargs);
  Simulator simulator(arm, task, options);
  Recorder recorder(arm.dof());
  const RunResult r = simulator.run(&recorder);
  const int n = arm.dof();
  return {std::string(to_string(r.status)),
          summary(program, task, r),
          column(recorder.t),
          rows(recorder.q, n),
          rows(recorder.qd, n),
          rows(recorder.tau, n),
          column(recorder.potential),
          column(recorder.energy)};
}

// natmo.CompileError (its `diagnostics`: a list of (file, line, column,
// message)), and the C++ layers' errors as ValueError.
void bind_errors(py::module_& m) {
  static py::exception<CompileFailure> compile_error(m, "CompileError");
  compile_error_type() = compile_error;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const CompileFailure& e) {
      py::object error = compile_error_type()(e.text);
      error.attr("diagnostics") = py::cast(e.diagnostics);
      PyErr_SetObject(compile_error_type().ptr(), error.ptr());
    } catch (const natmo::LawError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const natmo::SimulationError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const natmo::ModelError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
}

// natmo.Model.
void bind_model(py::module_& m) {
  py::class_<Model, std::shared_ptr<Model>>(
      m, "Model",
      "The arm: kinematics and rigid-body dynamics (M(q) qdd + C(q, qd) qd + "
      "g(q) = tau). Frames are named as in the robot; 'tip' is its tip.")
      .def_property_readonly("name",
                             [](const Model& s) { return s.arm().name; })
      .def_property_readonly("dof", &Model::dof)
      .def_property_readonly("joint_names", &Model::joint_names)
      .def_property_readonly("frame_names", &Model::frame_names)
      .def_property_readonly(
          "lower_limits",
          [](const Model& s) { return s.joint_values(&natmo::Joint::lower); })
      .def_property_readonly(
          "upper_limits",
          [](const Model& s) { return s.joint_values(&natmo::Joint::upper); })
      .def_property_readonly(
          "velocity_limits",
          [](const Model& s) {
            return s.joint_values(&natmo::Joint::velocity_limit);
          })
      .def_property_readonly(
          "effort_limits",
          [](const Model& s) {
            return s.joint_values(&natmo::Joint::effort_limit);
          })
      .def("frame_pose", &Model::frame_pose, py::arg("q"),
           py::arg("frame") = "tip",
           "The frame's pose in the base frame, a 4x4 matrix.")
      .def(
          "tip_pose",
          [](Model& s, const Vector& q) { return s.frame_pose(q, "tip"); },
          py::arg("q"), "The tip's pose in the base frame, a 4x4 matrix.")
      .def(
          "jacobian", &Model::jacobian, py::arg("q"), py::arg("frame") = "tip",
          "The frame origin's geometric Jacobian, 6 x dof (linear rows first).")
      .def("gravity", &Model::gravity, py::arg("q"), "g(q)")
      .def("mass_matrix", &Model::mass_matrix, py::arg("q"), "M(q)")
      .def("coriolis", &Model::coriolis, py::arg("q"), py::arg("qd"),
           "C(q, qd) qd")
      .def("forward_dynamics", &Model::forward_dynamics, py::arg("q"),
           py::arg("qd"), py::arg("tau"), "qdd = M^-1 (tau - C qd - g)")
      .def("step", &Model::step, py::arg("q"), py::arg("qd"), py::arg("tau"),
           py::arg("dt"),
           "One RK4 step of the dynamics under tau held over dt: (q, qd).");
}

// natmo.Law.
void bind_law(py::module_& m) {
  py::class_<PyLaw, std::shared_ptr<PyLaw>>(
      m, "Law",
      "A task's compiled law tau = g(q) - K2 qd - grad phi(q), clamped at "
      "the effort limits, with online updates of its scene and goals.")
      .def_property_readonly("dof", &PyLaw::dof)
      .def_property_readonly("task",
                             [](const PyLaw& s) { return s.task().name; })
      .def_property_readonly("model", &PyLaw::model)
      .def_property_readonly("terms", &PyLaw::term_names)
      .def_property_readonly("goals", &PyLaw::goal_names)
      .def_property_readonly("objects", &PyLaw::object_names)
      .def_property_readonly("saturated",
                             [](const PyLaw& s) { return s.law().saturated(); })
      .def_property_readonly("governed",
                             [](const PyLaw& s) { return s.law().governed(); })
      .def("torque", &PyLaw::torque, py::arg("q"), py::arg("qd"),
           "The command at (q, qd) [N m or N], a new array.")
      .def("potential", &PyLaw::potential, py::arg("q"), "phi(q)")
      .def("gradient", &PyLaw::gradient, py::arg("q"), "grad phi(q)")
      .def("set_object_pose", &PyLaw::set_object_pose, py::arg("name"),
           py::arg("pose"),
           "Moves a scene object: pose is a 4x4 matrix, (x, y, z, qx, qy, qz, "
           "qw) or (x, y, z) [m] (keeping its rotation), in the base frame.")
      .def("object_pose", &PyLaw::object_pose, py::arg("name"))
      .def("set_goal", &PyLaw::set_goal, py::arg("name"),
           py::arg("value") = py::none(), py::arg("stiffness") = py::none(),
           "Retargets a goal: a joint goal's values [rad | m], a point goal's "
           "point [m], an orientation goal's rotation (3x3 or quaternion x, y, "
           "z, w); stiffness a number, a diagonal or a matrix (positive "
           "definite).")
      .def("goal", &PyLaw::goal_value, py::arg("name"),
           "The goal's current target.");
}

// natmo.RunResult.
void bind_run_result(py::module_& m) {
  py::class_<PyRunResult>(m, "RunResult",
                          "A simulated run: status, summary (a dict) and the "
                          "trajectory at every control sample.")
      .def_readonly("status", &PyRunResult::status)
      .def_readonly("summary", &PyRunResult::summary)
      .def_readonly("t", &PyRunResult::t)
      .def_readonly("q", &PyRunResult::q)
      .def_readonly("qd", &PyRunResult::qd)
      .def_readonly("tau", &PyRunResult::tau)
      .def_readonly("potential", &PyRunResult::potential)
      .def_readonly("energy", &PyRunResult::energy)
      .def("__repr__", [](const PyRunResult& r) {
        return fmt::format("<natmo.RunResult {} at t = {:g} s>", r.status,
                           r.summary["end_time"].cast<double>());
      });
}

// natmo.Program and natmo.compile.
void bind_program(py::module_& m) {
  py::class_<ProgramData, std::shared_ptr<ProgramData>>(
      m, "Program", "A compiled task file: its tasks, robot and IR.")
      .def_property_readonly(
          "source", [](const ProgramData& p) { return p.program.source; })
      .def_property_readonly("tasks", &ProgramData::task_names)
      .def_readonly("warnings", &ProgramData::warnings)
      .def_property_readonly("model",
                             [](const std::shared_ptr<ProgramData>& p) {
                               return std::make_shared<Model>(p);
                             })
      .def(
          "ir",
          [](const ProgramData& p, const std::string& format) {
            if (format == "text") return natmo::ir::to_text(p.program);
            if (format == "json") return natmo::ir::to_json(p.program);
            throw_value_error(fmt::format(
                "ir(): format '{}' is not one of text, json", format));
          },
          py::arg("format") = "text", "The lowered IR, as text or JSON.")
      .def(
          "start",
          [](const ProgramData& p, const std::optional<std::string>& task) {
            return Eigen::VectorXd(p.task(task).start);
          },
          py::arg("task") = py::none(), "The task's start q.")
      .def(
          "law",
          [](const std::shared_ptr<ProgramData>& p,
             const std::optional<std::string>& task, double control_period,
             double governor_fraction) {
            return std::make_shared<PyLaw>(p, p->task(task), control_period,
                                           governor_fraction);
          },
          py::arg("task") = py::none(), py::arg("control_period") = 1e-3,
          py::arg("governor_fraction") = 0.99,
          "The task's law. With `on limit govern` it bends its command into "
          "the limits over one control_period [s].")
      .def(
          "run",
          [](const std::shared_ptr<ProgramData>& p,
             const std::optional<std::string>& task, const py::kwargs& kwargs) {
            return run(*p, p->task(task), kwargs);
          },
          py::arg("task") = py::none(),
          "Simulates the task as `natmo run` does. Options: duration, dt, "
          "control_period [s], seed, integrator ('rk4', 'euler'), limits "
          "('stop', 'report', 'govern'), goal_influence_cap, payload [kg], "
          "friction, velocity_noise [rad/s], log_every, stop_at_convergence.");

  m.def("compile", &compile_object, py::arg("source"),
        py::arg("name") = py::none(),
        "Compiles a task file (a path) or task text (name: the name its "
        "diagnostics give it). Raises natmo.CompileError with .diagnostics, "
        "a list of (file, line, column, message).");
}

}  // namespace
}  // namespace natmo::python

PYBIND11_MODULE(natmo, m) {
  using namespace natmo::python;
  m.doc() =
      "natmo: robot tasks as potential fields. compile() a task, run() it on "
      "the simulated arm, or take its law() into your own loop. SI units.";
  m.attr("__version__") = NATMO_VERSION;
  bind_errors(m);
  bind_model(m);
  bind_law(m);
  bind_run_result(m);
  bind_program(m);
}
