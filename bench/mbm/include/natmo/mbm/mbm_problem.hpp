// MotionBenchMaker problems: a MoveIt planning scene (sceneNNNN.yaml) and a
// motion plan request (requestNNNN.yaml) per problem, grouped in one folder
// per family. The scene's objects are read by the compiler (`scene NAME from
// "file.yaml"`); this file reads the request's joint-space start and goal and
// finds the problems of a benchmark folder.
#pragma once

#include <Eigen/Core>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "natmo/model/arm_model.hpp"

namespace natmo {

// A problem file that cannot be used; the message names the file and field.
class MbmError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The joint values of a request, by joint name (fingers included).
struct MbmRequest {
  std::map<std::string, double> start;  // start_state.joint_state
  std::map<std::string, double> goal;   // goal_constraints[0].joint_constraints
};

// Reads start_state.joint_state.{name, position} and
// goal_constraints[0].joint_constraints[{joint_name, position}]. Throws
// MbmError.
MbmRequest read_mbm_request(const std::string& path);

// The values of `joints` in the model's joint order (joints the model does
// not have, e.g. the fingers, are ignored). Throws MbmError naming the first
// model joint that `joints` lacks; `what` ("start", "goal") and `path` are for
// that message.
Eigen::VectorXd mbm_joint_vector(const ArmModel& model,
                                 const std::map<std::string, double>& joints,
                                 const std::string& what,
                                 const std::string& path);

struct MbmProblemFiles {
  std::string family;  // the folder's name, e.g. "bookshelf_small_panda"
  int number = 0;      // NNNN
  std::string scene;   // path of sceneNNNN.yaml
  std::string request;
  std::string id() const;  // "family/NNNN"
};

struct MbmSelection {
  std::vector<std::string> families;  // empty: every family
  int limit = -1;                     // the first N problems of each family
};

// The problems under `dir`: either one folder per family holding
// sceneNNNN.yaml + requestNNNN.yaml pairs, or `dir` itself holding them.
// Families and problems are sorted (by name, by number). Throws MbmError when
// `dir` is not a folder, holds no problem, a request has no scene, or a
// selected family does not exist (naming the ones that do).
std::vector<MbmProblemFiles> find_mbm_problems(const std::string& dir,
                                               const MbmSelection& selection);

}  // namespace natmo
