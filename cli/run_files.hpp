// What natmo run writes beside trajectory.csv (and what the replays of
// natmo test --report carry): summary.json, the run's outcome; scene.json,
// the arm's chain and collision primitives (with their cover spheres), the
// scene's objects, the goals and the task's stability analysis, so that a
// report can draw the run without the task file.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "natmo/compiler/analysis.hpp"
#include "natmo/ir/ir.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/planning/replan.hpp"
#include "natmo/runtime/simulation.hpp"

namespace natmo::cli {

// summary.json (docs/cli.md lists its fields).
// summary.json's pieces, also for a sequence's summary (cmd_run.cpp): a
// vector as a list; "limits" (per kind the per-joint peaks, limits and
// ratios); "final_errors" (each goal's error against its tolerance);
// "adaptation" (`gravity adaptive`: the estimate against the plant's payload
// and their gravity torques at the final q).
nlohmann::ordered_json vector_list_json(const Eigen::VectorXd& v);
nlohmann::ordered_json run_limits_json(const ArmModel& model,
                                       const LimitReport& limits);
nlohmann::ordered_json final_errors_json(const std::vector<GoalError>& goals);
nlohmann::ordered_json adaptation_json(const AdaptationReport& a);

nlohmann::ordered_json summary_json(const std::string& file,
                                    const ir::Task& task, const ArmModel& model,
                                    const RunResult& r,
                                    const SimulationOptions& sim,
                                    const ReplanOptions& replan,
                                    bool payload_known);

// scene.json; `analysis` may be null (none run).
nlohmann::ordered_json scene_json(const ArmModel& model, const ir::Task& task,
                                  const compiler::StabilityReport* analysis);

}  // namespace natmo::cli
