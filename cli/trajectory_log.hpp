// trajectory.csv: one row per logged control sample (natmo run --out, and
// the replays of natmo test --report). The header names each column and its
// unit:
//   t [s], q:JOINT [rad], qd:JOINT [rad/s], tau:JOINT [N m] (prismatic
//   joints: m, m/s, N), potential [J], kinetic [J], energy [J], mode,
//   term:NAME [J] (one per term; the obstacle terms one per scene object,
//   term:avoid_OBJECT), tip_x/y/z [m] (the tip frame's origin, base frame),
//   error:GOAL [m or rad] (each goal's error), and under `gravity adaptive`
//   estimate_mass [kg], estimate_mcx/y/z [kg m].
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_data.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/runtime/simulation.hpp"
#include "natmo/runtime/stall.hpp"

namespace natmo::cli {

// The term columns: one per term, except that the obstacle terms (one per
// `avoid` statement, each a selection of robot spheres and scene objects)
// give one column per scene object they reach, "avoid_OBJECT", the sum of
// every obstacle pair on that object.
struct TermColumns {
  std::vector<std::string> names;
  std::vector<int> column_of_term;    // -1: an obstacle term
  std::vector<int> column_of_object;  // -1: no obstacle pair on it
  explicit TermColumns(const ir::Task& task);
};

class TrajectoryLog {
 public:
  // Keeps references to model and task. `estimate`: the columns of the
  // law's payload estimate under `gravity adaptive`, estimate_mass [kg] and
  // estimate_mcx/y/z [kg m] (0 on a sample without one).
  TrajectoryLog(const ArmModel& model, const ir::Task& task,
                bool estimate = false);

  const std::string& header() const { return header_; }  // with its newline
  // Appends the sample's row (with its newline) to `line`.
  void append_row(const Sample& s, std::string& line);

 private:
  const ArmModel& model_;
  TermColumns columns_;
  ArmData data_;
  GoalMonitor goals_;
  std::vector<double> column_values_;
  bool estimate_;
  std::string header_;
};

}  // namespace natmo::cli
