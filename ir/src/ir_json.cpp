// The IR as JSON and back (nlohmann_json). Numbers are written exactly
// (shortest round-trip form), so from_json(to_json(p)) reproduces p.
#include <fmt/format.h>

#include <cstdint>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "natmo/ir/ir.hpp"

namespace natmo::ir {

using nlohmann::json;

namespace {

// ---- Writing ----

json vec_json(const Eigen::VectorXd& v) {
  json out = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v[i]);
  return out;
}

json mat_json(const Eigen::MatrixXd& m) {
  json out = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    out.push_back(vec_json(m.row(r).transpose()));
  }
  return out;
}

json pose_json(const Eigen::Isometry3d& p) {
  return {{"position", vec_json(p.translation())},
          {"rotation", mat_json(p.linear())}};
}

json loc_json(const SourceLoc& loc) {
  return {{"file", loc.file}, {"line", loc.line}, {"column", loc.column}};
}

json object_json(const SceneObject& o) {
  return {{"name", o.name},
          {"shape", to_string(o.shape)},
          {"pose", pose_json(o.pose)},
          {"radius", o.radius},
          {"length", o.length},
          {"size", vec_json(o.size)},
          {"loc", loc_json(o.loc)}};
}

json expr_json(const Expr& e) {
  json nodes = json::array();
  for (const ExprNode& n : e.nodes) {
    json node = {{"op", to_string(n.op)}};
    if (n.op == Op::kConst) node["value"] = n.value;
    if (n.op == Op::kVar) node["var"] = n.var;
    if (n.a != kNoNode) node["a"] = n.a;
    if (n.b != kNoNode) node["b"] = n.b;
    nodes.push_back(node);
  }
  json vars = json::array();
  for (const ExprVar& v : e.vars) {
    vars.push_back(
        {{"name", v.name}, {"input", v.input}, {"component", v.component}});
  }
  return {{"nodes", nodes},
          {"vars", vars},
          {"root", e.root},
          {"gradient", e.gradient}};
}

json map_json(const TaskMap& m) {
  json out = {{"kind", to_string(m.kind)}};
  switch (m.kind) {
    case MapKind::kJoints:
      out["joints"] = m.joints;
      break;
    case MapKind::kPoint:
      out["offset"] = vec_json(m.offset);
      [[fallthrough]];
    case MapKind::kOrientation:
      out["frame"] = m.frame;
      out["frame_index"] = m.frame_index;
      out["body"] = m.body;
      out["point"] = vec_json(m.point);
      break;
    case MapKind::kDistance:
      out["collision"] = m.collision;
      if (m.is_selection()) {
        if (m.collision == kListed) out["collisions"] = m.collisions;
        out["object"] = m.object;
        if (m.object == kListed) out["objects"] = m.objects;
        if (m.object >= 0) out["object_name"] = m.object_name;
        out["pair_count"] = m.pair_count;
        break;
      }
      out["sphere"] = m.sphere;
      out["body"] = m.body;
      out["point"] = vec_json(m.point);
      out["radius"] = m.radius;
      out["link"] = m.link;
      out["object"] = m.object;
      out["object_name"] = m.object_name;
      break;
    case MapKind::kExpression: {
      out["expr"] = expr_json(m.expr);
      json inputs = json::array();
      for (const TaskMap& in : m.inputs) inputs.push_back(map_json(in));
      out["inputs"] = inputs;
      break;
    }
  }
  return out;
}

json potential_json(const Potential& p) {
  json out = {{"kind", to_string(p.kind)}};
  switch (p.kind) {
    case PotentialKind::kQuadratic:
      out["target"] = vec_json(p.target);
      out["stiffness"] = mat_json(p.stiffness);
      if (p.pull_limit.size() > 0) out["pull_limit"] = vec_json(p.pull_limit);
      break;
    case PotentialKind::kFiras:
      out["eta"] = p.eta;
      out["rho0"] = p.rho0;
      break;
    case PotentialKind::kBarrier:
      out["margin"] = p.margin;
      out["gain"] = p.gain;
      out["lower"] = vec_json(p.lower);
      out["upper"] = vec_json(p.upper);
      break;
    case PotentialKind::kOrientation:
      out["stiffness"] = mat_json(p.rotation_stiffness);
      out["target_rotation"] = mat_json(p.target_rotation);
      break;
    case PotentialKind::kExpression:
      break;
    case PotentialKind::kCurve:
      out["target"] = vec_json(p.target);
      out["stiffness"] = p.tube_stiffness;
      out["pull"] = p.pull;
      out["radius"] = p.curve_radius;
      out["points"] = mat_json(p.curve_points);
      out["samples"] = mat_json(p.curve);
      out["arc"] = vec_json(p.curve_arc);
      break;
  }
  return out;
}

json inertial_json(const Inertial& in) {
  return {{"mass", in.mass},
          {"com", vec_json(in.com)},
          {"inertia", mat_json(in.inertia)}};
}

json shape_json(const CollisionShape& s) {
  return {{"kind", to_string(s.kind)},
          {"body", s.body},
          {"link", s.link},
          {"origin", pose_json(s.origin)},
          {"radius", s.radius},
          {"length", s.length},
          {"size", vec_json(s.size)}};
}

json dh_json(const DhTable& t) {
  json rows = json::array();
  for (const DhRow& r : t.rows) {
    json shapes = json::array();
    for (const CollisionShape& s : r.collisions)
      shapes.push_back(shape_json(s));
    rows.push_back({{"type", to_string(r.type)},
                    {"a", r.a},
                    {"alpha", r.alpha},
                    {"d", r.d},
                    {"theta", r.theta},
                    {"inertial", inertial_json(r.inertial)},
                    {"lower", r.lower},
                    {"upper", r.upper},
                    {"velocity_limit", r.velocity_limit},
                    {"effort_limit", r.effort_limit},
                    {"acceleration_limit", r.acceleration_limit},
                    {"armature", r.armature},
                    {"viscous_friction", r.viscous_friction},
                    {"coulomb_friction", r.coulomb_friction},
                    {"collisions", shapes}});
  }
  return {{"name", t.name},
          {"convention", to_string(t.convention)},
          {"rows", rows},
          {"tool", pose_json(t.tool)},
          {"gravity", vec_json(t.gravity)}};
}

json expectation_json(const Expectation& e) {
  json out = {{"kind", to_string(e.kind)},
              {"within", e.within},
              {"tolerance", e.tolerance},
              {"angle_tolerance", e.angle_tolerance},
              {"loc", loc_json(e.loc)},
              {"stall_class",
               e.stall_class ? to_string(*e.stall_class) : std::string_view()},
              {"status", e.kind == ExpectKind::kStatus ? to_string(e.status)
                                                       : std::string_view()},
              {"max_replans", e.max_replans},
              {"q_near", vec_json(e.q_near)},
              {"max_torque", e.max_torque},
              {"max_distance", e.max_distance},
              {"random_starts", e.random_starts},
              {"within_limits", e.within_limits},
              {"seed", e.seed},
              {"text", e.text}};
  if (e.kind == ExpectKind::kOutcome) out["outcome"] = to_string(e.outcome);
  if (e.step >= 0) out["step"] = e.step;
  return out;
}

json payload_json(const PlantPayload& payload) {
  return {{"mass", payload.mass},
          {"com", vec_json(payload.com)},
          {"inertia", mat_json(payload.inertia)},
          {"loc", loc_json(payload.loc)}};
}

json task_json(const Task& t) {
  json objects = json::array();
  for (const SceneObject& o : t.objects) objects.push_back(object_json(o));
  json terms = json::array();
  for (const Term& term : t.terms) {
    terms.push_back({{"name", term.name},
                     {"weight", term.weight},
                     {"statement", term.statement},
                     {"loc", loc_json(term.loc)},
                     {"map", map_json(term.map)},
                     {"potential", potential_json(term.potential)}});
  }
  json expectations = json::array();
  for (const Expectation& e : t.expectations)
    expectations.push_back(expectation_json(e));
  json task = {
      {"name", t.name},
      {"loc", loc_json(t.loc)},
      {"scene", t.scene},
      {"objects", objects},
      {"start", vec_json(t.start)},
      {"terms", terms},
      {"damping", mat_json(t.damping)},
      {"damping_loc", loc_json(t.damping_loc)},
      {"gravity", to_string(t.gravity)},
      {"effort_limits", vec_json(t.effort_limits)},
      {"stall",
       {{"velocity", t.stall.velocity},
        {"window", t.stall.window},
        {"progress", t.stall.progress}}},
      {"replan",
       {{"enabled", t.replan.enabled},
        {"planner", to_string(t.replan.planner)},
        {"time", t.replan.time},
        {"attempts", t.replan.attempts},
        {"ahead", t.replan.ahead},
        {"loc", loc_json(t.replan.loc)}}},
      {"on_limit",
       {{"action", to_string(t.on_limit)}, {"loc", loc_json(t.on_limit_loc)}}},
      {"expectations", expectations},
      {"notes", t.notes}};
  // Only when stated, so that the IR of every other task reads as before.
  if (t.plant_payload) {
    const PlantPayload& payload = *t.plant_payload;
    task["plant_payload"] = payload_json(payload);
  }
  if (t.gravity == GravityMode::kAdaptive) {
    const GravityAdaptation& a = t.adaptation;
    task["adaptation"] = {{"rate", a.rate},
                          {"position_gain", a.position_gain},
                          {"mass_bound", a.mass_bound},
                          {"com_bound", a.com_bound},
                          {"identification_rate", a.identification_rate},
                          {"loc", loc_json(a.loc)}};
  }
  if (t.plant_stops) task["plant_stops"] = {{"loc", loc_json(*t.plant_stops)}};
  if (!t.speed_profile.empty()) {
    task["speed_profile"] = {
        {"term", t.speed_profile.term},
        {"speed", vec_json(t.speed_profile.speed)},
        {"deceleration", vec_json(t.speed_profile.deceleration)},
        {"approach", vec_json(t.speed_profile.approach)},
        {"brake_limit", vec_json(t.speed_profile.brake_limit)},
        {"rate", t.speed_profile.rate}};
  }
  if (t.plant_friction) {
    task["plant_friction"] = {{"loc", loc_json(*t.plant_friction)}};
  }
  return task;
}

// ---- Reading ----

// Every access goes through `field`, so errors name the path.
const json& field(const json& j, const char* key, const std::string& path) {
  if (!j.is_object() || !j.contains(key)) {
    throw std::runtime_error(
        fmt::format("IR JSON: missing field '{}' in {}", key, path));
  }
  return j.at(key);
}

template <class T>
T get(const json& j, const char* key, const std::string& path) {
  try {
    return field(j, key, path).get<T>();
  } catch (const json::exception& e) {
    throw std::runtime_error(
        fmt::format("IR JSON: field '{}' in {}: {}", key, path, e.what()));
  }
}

// An optional field: `fallback` when absent, else as `get`.
template <class T>
T get_or(const json& j, const char* key, const std::string& path, T fallback) {
  if (!j.is_object() || !j.contains(key)) return fallback;
  return get<T>(j, key, path);
}

Eigen::VectorXd read_vec(const json& j, const char* key,
                         const std::string& path) {
  const auto v = get<std::vector<double>>(j, key, path);
  return Eigen::Map<const Eigen::VectorXd>(v.data(),
                                           static_cast<Eigen::Index>(v.size()));
}

Eigen::Vector3d read_vec3(const json& j, const char* key,
                          const std::string& path) {
  const Eigen::VectorXd v = read_vec(j, key, path);
  if (v.size() != 3) {
    throw std::runtime_error(
        fmt::format("IR JSON: field '{}' in {} needs 3 numbers", key, path));
  }
  return v;
}

Eigen::MatrixXd read_mat(const json& j, const char* key,
                         const std::string& path) {
  const auto rows = get<std::vector<std::vector<double>>>(j, key, path);
  const Eigen::Index n = static_cast<Eigen::Index>(rows.size());
  const Eigen::Index m = n ? static_cast<Eigen::Index>(rows[0].size()) : 0;
  Eigen::MatrixXd out(n, m);
  for (Eigen::Index r = 0; r < n; ++r) {
    if (static_cast<Eigen::Index>(rows[r].size()) != m) {
      throw std::runtime_error(fmt::format(
          "IR JSON: field '{}' in {}: rows of different lengths", key, path));
    }
    for (Eigen::Index c = 0; c < m; ++c) out(r, c) = rows[r][c];
  }
  return out;
}

Eigen::Isometry3d read_pose(const json& j, const char* key,
                            const std::string& path) {
  const json& p = field(j, key, path);
  const std::string sub = path + "." + key;
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.translation() = read_vec3(p, "position", sub);
  const Eigen::MatrixXd r = read_mat(p, "rotation", sub);
  if (r.rows() != 3 || r.cols() != 3) {
    throw std::runtime_error("IR JSON: rotation in " + sub + " is not 3x3");
  }
  out.linear() = r;
  return out;
}

SourceLoc read_loc(const json& j, const char* key, const std::string& path) {
  const json& l = field(j, key, path);
  const std::string sub = path + "." + key;
  return {get<std::string>(l, "file", sub), get<int>(l, "line", sub),
          get<int>(l, "column", sub)};
}

// An enum declared from a .def list (natmo/ir/enum_list.hpp).
template <class Enum>
Enum parse_listed_enum(const std::string& text, const char* key,
                       const std::string& path) {
  if (const std::optional<Enum> value = parse_enum<Enum>(text)) return *value;
  throw std::runtime_error(fmt::format(
      "IR JSON: field '{}' in {}: unknown value '{}' (expected one of {})", key,
      path, text, fmt::join(natmo::enum_names<Enum>(), ", ")));
}
template <class Enum>
Enum read_listed_enum(const json& j, const char* key, const std::string& path) {
  return parse_listed_enum<Enum>(get<std::string>(j, key, path), key, path);
}

SceneObject read_object(const json& j, const std::string& path) {
  SceneObject o;
  o.name = get<std::string>(j, "name", path);
  o.shape = read_listed_enum<ObjectShape>(j, "shape", path);
  o.pose = read_pose(j, "pose", path);
  o.radius = get<double>(j, "radius", path);
  o.length = get<double>(j, "length", path);
  o.size = read_vec3(j, "size", path);
  o.loc = read_loc(j, "loc", path);
  return o;
}

Expr read_expr(const json& j, const std::string& path) {
  Expr e;
  const json& nodes = field(j, "nodes", path);
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const std::string sub = fmt::format("{}.nodes[{}]", path, i);
    const json& n = nodes[i];
    ExprNode node;
    const auto op = get<std::string>(n, "op", sub);
    const std::optional<Op> parsed = parse_enum<Op>(op);
    if (!parsed)
      throw std::runtime_error("IR JSON: unknown op '" + op + "' in " + sub);
    node.op = *parsed;
    if (node.op == Op::kConst) node.value = get<double>(n, "value", sub);
    if (node.op == Op::kVar) node.var = get<int>(n, "var", sub);
    if (arity(node.op) >= 1) node.a = get<NodeId>(n, "a", sub);
    if (arity(node.op) == 2) node.b = get<NodeId>(n, "b", sub);
    e.nodes.push_back(node);
  }
  const json& vars = field(j, "vars", path);
  for (std::size_t i = 0; i < vars.size(); ++i) {
    const std::string sub = fmt::format("{}.vars[{}]", path, i);
    e.vars.push_back({get<std::string>(vars[i], "name", sub),
                      get<int>(vars[i], "input", sub),
                      get<int>(vars[i], "component", sub)});
  }
  e.root = get<NodeId>(j, "root", path);
  e.gradient = get<std::vector<NodeId>>(j, "gradient", path);
  const std::string problem = validate(e);
  if (!problem.empty())
    throw std::runtime_error("IR JSON: " + path + ": " + problem);
  return e;
}

TaskMap read_map(const json& j, const std::string& path) {
  TaskMap m;
  m.kind = read_listed_enum<MapKind>(j, "kind", path);
  switch (m.kind) {
    case MapKind::kJoints:
      m.joints = get<std::vector<int>>(j, "joints", path);
      break;
    case MapKind::kPoint:
      m.offset = read_vec3(j, "offset", path);
      [[fallthrough]];
    case MapKind::kOrientation:
      m.frame = get<std::string>(j, "frame", path);
      m.frame_index = get<int>(j, "frame_index", path);
      m.body = get<int>(j, "body", path);
      m.point = read_vec3(j, "point", path);
      break;
    case MapKind::kDistance:
      m.collision = get<int>(j, "collision", path);
      if (m.is_selection()) {
        if (m.collision == kListed) {
          m.collisions = get<std::vector<int>>(j, "collisions", path);
        }
        m.object = get<int>(j, "object", path);
        if (m.object == kListed) {
          m.objects = get<std::vector<int>>(j, "objects", path);
        }
        if (m.object >= 0) {
          m.object_name = get<std::string>(j, "object_name", path);
        }
        m.pair_count = get<int>(j, "pair_count", path);
        break;
      }
      m.sphere = get<int>(j, "sphere", path);
      m.body = get<int>(j, "body", path);
      m.point = read_vec3(j, "point", path);
      m.radius = get<double>(j, "radius", path);
      m.link = get<std::string>(j, "link", path);
      m.object = get<int>(j, "object", path);
      m.object_name = get<std::string>(j, "object_name", path);
      break;
    case MapKind::kExpression: {
      m.expr = read_expr(field(j, "expr", path), path + ".expr");
      const json& inputs = field(j, "inputs", path);
      for (std::size_t i = 0; i < inputs.size(); ++i) {
        m.inputs.push_back(
            read_map(inputs[i], fmt::format("{}.inputs[{}]", path, i)));
      }
      break;
    }
  }
  return m;
}

Potential read_potential(const json& j, const std::string& path) {
  Potential p;
  p.kind = read_listed_enum<PotentialKind>(j, "kind", path);
  switch (p.kind) {
    case PotentialKind::kQuadratic:
      p.target = read_vec(j, "target", path);
      p.stiffness = read_mat(j, "stiffness", path);
      if (j.contains("pull_limit"))
        p.pull_limit = read_vec(j, "pull_limit", path);
      break;
    case PotentialKind::kFiras:
      p.eta = get<double>(j, "eta", path);
      p.rho0 = get<double>(j, "rho0", path);
      break;
    case PotentialKind::kBarrier:
      p.margin = get<double>(j, "margin", path);
      p.gain = get<double>(j, "gain", path);
      p.lower = read_vec(j, "lower", path);
      p.upper = read_vec(j, "upper", path);
      break;
    case PotentialKind::kOrientation: {
      const Eigen::MatrixXd r = read_mat(j, "target_rotation", path);
      const Eigen::MatrixXd k = read_mat(j, "stiffness", path);
      if (r.rows() != 3 || r.cols() != 3 || k.rows() != 3 || k.cols() != 3) {
        throw std::runtime_error("IR JSON: target_rotation in " + path +
                                 " is not 3x3");
      }
      p.target_rotation = r;
      p.rotation_stiffness = k;
      break;
    }
    case PotentialKind::kExpression:
      break;
    case PotentialKind::kCurve:
      p.target = read_vec(j, "target", path);
      p.tube_stiffness = get<double>(j, "stiffness", path);
      p.pull = get<double>(j, "pull", path);
      p.curve_radius = get<double>(j, "radius", path);
      p.curve_points = read_mat(j, "points", path);
      p.curve = read_mat(j, "samples", path);
      p.curve_arc = read_vec(j, "arc", path);
      break;
  }
  return p;
}

Inertial read_inertial(const json& j, const std::string& path) {
  Inertial in;
  in.mass = get<double>(j, "mass", path);
  in.com = read_vec3(j, "com", path);
  const Eigen::MatrixXd i = read_mat(j, "inertia", path);
  if (i.rows() != 3 || i.cols() != 3) {
    throw std::runtime_error("IR JSON: inertia in " + path + " is not 3x3");
  }
  in.inertia = i;
  return in;
}

DhTable read_dh(const json& j, const std::string& path) {
  DhTable t;
  t.name = get<std::string>(j, "name", path);
  t.convention = read_listed_enum<DhConvention>(j, "convention", path);
  const json& rows = field(j, "rows", path);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::string sub = fmt::format("{}.rows[{}]", path, i);
    const json& r = rows[i];
    DhRow row;
    row.type = read_listed_enum<JointType>(r, "type", sub);
    row.a = get<double>(r, "a", sub);
    row.alpha = get<double>(r, "alpha", sub);
    row.d = get<double>(r, "d", sub);
    row.theta = get<double>(r, "theta", sub);
    row.inertial = read_inertial(field(r, "inertial", sub), sub + ".inertial");
    row.lower = get<double>(r, "lower", sub);
    row.upper = get<double>(r, "upper", sub);
    row.velocity_limit = get<double>(r, "velocity_limit", sub);
    row.effort_limit = get<double>(r, "effort_limit", sub);
    row.acceleration_limit =
        get_or<double>(r, "acceleration_limit", sub, 1e300);
    row.armature = get<double>(r, "armature", sub);
    row.viscous_friction = get<double>(r, "viscous_friction", sub);
    row.coulomb_friction = get<double>(r, "coulomb_friction", sub);
    const json& shapes = field(r, "collisions", sub);
    for (std::size_t k = 0; k < shapes.size(); ++k) {
      const std::string ss = fmt::format("{}.collisions[{}]", sub, k);
      CollisionShape s;
      s.kind = read_listed_enum<ShapeKind>(shapes[k], "kind", ss);
      s.body = get<int>(shapes[k], "body", ss);
      s.link = get<std::string>(shapes[k], "link", ss);
      s.origin = read_pose(shapes[k], "origin", ss);
      s.radius = get<double>(shapes[k], "radius", ss);
      s.length = get<double>(shapes[k], "length", ss);
      s.size = read_vec3(shapes[k], "size", ss);
      row.collisions.push_back(s);
    }
    t.rows.push_back(row);
  }
  t.tool = read_pose(j, "tool", path);
  t.gravity = read_vec3(j, "gravity", path);
  return t;
}

Expectation read_expectation(const json& x_in, const std::string& sub) {
  Expectation e;
  e.kind = read_listed_enum<ExpectKind>(x_in, "kind", sub);
  e.within = get<double>(x_in, "within", sub);
  e.tolerance = get<double>(x_in, "tolerance", sub);
  e.loc = read_loc(x_in, "loc", sub);
  // Fields added with the expectation kinds beyond converged and no
  // collision: absent in older IR files, so they default.
  const json& x = x_in;
  const std::string stall_class =
      get_or<std::string>(x, "stall_class", sub, "");
  if (!stall_class.empty())
    e.stall_class =
        parse_listed_enum<StallClass>(stall_class, "stall_class", sub);
  const std::string status = get_or<std::string>(x, "status", sub, "");
  if (!status.empty())
    e.status = parse_listed_enum<RunStatus>(status, "status", sub);
  e.max_replans = get_or<int>(x, "max_replans", sub, 0);
  if (x.contains("q_near")) e.q_near = read_vec(x, "q_near", sub);
  e.max_torque = get_or<double>(x, "max_torque", sub, 0.0);
  e.max_distance = get_or<double>(x, "max_distance", sub, 0.0);
  e.angle_tolerance = get_or<double>(x, "angle_tolerance", sub, 0.0);
  e.random_starts = get_or<int>(x, "random_starts", sub, 0);
  e.within_limits = get_or<bool>(x, "within_limits", sub, false);
  e.seed = get_or<std::uint64_t>(x, "seed", sub, 0);
  e.text = get_or<std::string>(x, "text", sub, "");
  const std::string outcome = get_or<std::string>(x_in, "outcome", sub, "");
  if (!outcome.empty())
    e.outcome = parse_listed_enum<SequenceOutcome>(outcome, "outcome", sub);
  e.step = get_or<int>(x_in, "step", sub, -1);
  return e;
}

json sequence_json(const Sequence& sequence) {
  json steps = json::array();
  for (const Step& step : sequence.steps) {
    json s = {{"name", step.name},
              {"task", step.task},
              {"known", step.known},
              {"release", step.release},
              {"until", to_string(step.until)},
              {"time", step.time},
              {"stall_class", step.stall_class ? to_string(*step.stall_class)
                                               : std::string_view()},
              {"next", step.next},
              {"on_failure", step.on_failure},
              {"loc", loc_json(step.loc)}};
    if (step.grasp) s["grasp"] = payload_json(*step.grasp);
    steps.push_back(s);
  }
  json expectations = json::array();
  for (const Expectation& e : sequence.expectations)
    expectations.push_back(expectation_json(e));
  return {{"name", sequence.name},
          {"steps", steps},
          {"expectations", expectations},
          {"loc", loc_json(sequence.loc)}};
}

PlantPayload read_payload(const json& payload, const std::string& sub) {
  PlantPayload plant;
  plant.mass = get<double>(payload, "mass", sub);
  if (!(plant.mass > 0.0)) {
    throw std::runtime_error(fmt::format(
        "IR JSON: {}.mass must be positive, but is {}", sub, plant.mass));
  }
  plant.com = read_vec3(payload, "com", sub);
  const Eigen::MatrixXd inertia = read_mat(payload, "inertia", sub);
  if (inertia.rows() != 3 || inertia.cols() != 3) {
    throw std::runtime_error(
        fmt::format("IR JSON: {}.inertia must be 3x3, but is {}x{}", sub,
                    inertia.rows(), inertia.cols()));
  }
  plant.inertia = inertia;
  plant.loc = read_loc(payload, "loc", sub);
  return plant;
}

Sequence read_sequence(const json& j, const std::string& path) {
  Sequence sequence;
  sequence.name = get<std::string>(j, "name", path);
  sequence.loc = read_loc(j, "loc", path);
  const json& steps = field(j, "steps", path);
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const std::string sub = fmt::format("{}.steps[{}]", path, i);
    const json& s = steps[i];
    Step step;
    step.name = get<std::string>(s, "name", sub);
    step.task = get<int>(s, "task", sub);
    step.known = get<bool>(s, "known", sub);
    step.release = get<bool>(s, "release", sub);
    step.until = read_listed_enum<StepCriterion>(s, "until", sub);
    step.time = get<double>(s, "time", sub);
    const std::string stall_class =
        get_or<std::string>(s, "stall_class", sub, "");
    if (!stall_class.empty())
      step.stall_class =
          parse_listed_enum<StallClass>(stall_class, "stall_class", sub);
    step.next = get<int>(s, "next", sub);
    step.on_failure = get<int>(s, "on_failure", sub);
    step.loc = read_loc(s, "loc", sub);
    if (s.contains("grasp"))
      step.grasp = read_payload(field(s, "grasp", sub), sub + ".grasp");
    sequence.steps.push_back(std::move(step));
  }
  const json& expectations = field(j, "expectations", path);
  for (std::size_t i = 0; i < expectations.size(); ++i) {
    sequence.expectations.push_back(read_expectation(
        expectations[i], fmt::format("{}.expectations[{}]", path, i)));
  }
  return sequence;
}

Task read_task(const json& j, const std::string& path) {
  Task t;
  t.name = get<std::string>(j, "name", path);
  t.loc = read_loc(j, "loc", path);
  t.scene = get<std::string>(j, "scene", path);
  const json& objects = field(j, "objects", path);
  for (std::size_t i = 0; i < objects.size(); ++i) {
    t.objects.push_back(
        read_object(objects[i], fmt::format("{}.objects[{}]", path, i)));
  }
  t.start = read_vec(j, "start", path);
  const json& terms = field(j, "terms", path);
  for (std::size_t i = 0; i < terms.size(); ++i) {
    const std::string sub = fmt::format("{}.terms[{}]", path, i);
    Term term;
    term.name = get<std::string>(terms[i], "name", sub);
    term.weight = get<double>(terms[i], "weight", sub);
    term.statement = get<std::string>(terms[i], "statement", sub);
    term.loc = read_loc(terms[i], "loc", sub);
    term.map = read_map(field(terms[i], "map", sub), sub + ".map");
    term.potential =
        read_potential(field(terms[i], "potential", sub), sub + ".potential");
    t.terms.push_back(std::move(term));
  }
  t.damping = read_mat(j, "damping", path);
  t.damping_loc = read_loc(j, "damping_loc", path);
  if (j.contains("speed_profile")) {
    const json& sp = field(j, "speed_profile", path);
    const std::string sub = path + ".speed_profile";
    t.speed_profile.term = get<int>(sp, "term", sub);
    t.speed_profile.speed = read_vec(sp, "speed", sub);
    t.speed_profile.deceleration = read_vec(sp, "deceleration", sub);
    t.speed_profile.approach = read_vec(sp, "approach", sub);
    t.speed_profile.brake_limit = read_vec(sp, "brake_limit", sub);
    t.speed_profile.rate = get<double>(sp, "rate", sub);
  }
  t.gravity = read_listed_enum<GravityMode>(j, "gravity", path);
  if (t.gravity == GravityMode::kAdaptive) {
    const json& a = field(j, "adaptation", path);
    const std::string sub = path + ".adaptation";
    t.adaptation.rate = get<double>(a, "rate", sub);
    t.adaptation.position_gain = get<double>(a, "position_gain", sub);
    t.adaptation.mass_bound = get<double>(a, "mass_bound", sub);
    t.adaptation.com_bound = get<double>(a, "com_bound", sub);
    t.adaptation.identification_rate =
        get<double>(a, "identification_rate", sub);
    t.adaptation.loc = read_loc(a, "loc", sub);
  }
  if (j.contains("plant_payload")) {
    const json& payload = field(j, "plant_payload", path);
    const std::string sub = path + ".plant_payload";
    t.plant_payload = read_payload(payload, sub);
  }
  if (j.contains("plant_stops")) {
    t.plant_stops =
        read_loc(field(j, "plant_stops", path), "loc", path + ".plant_stops");
  }
  if (j.contains("plant_friction")) {
    t.plant_friction = read_loc(field(j, "plant_friction", path), "loc",
                                path + ".plant_friction");
  }
  t.effort_limits = read_vec(j, "effort_limits", path);
  const json& stall = field(j, "stall", path);
  t.stall.velocity = get<double>(stall, "velocity", path + ".stall");
  t.stall.window = get<double>(stall, "window", path + ".stall");
  t.stall.progress = get<double>(stall, "progress", path + ".stall");
  const json& replan = field(j, "replan", path);
  const std::string rp = path + ".replan";
  t.replan.enabled = get<bool>(replan, "enabled", rp);
  t.replan.planner = read_listed_enum<Planner>(replan, "planner", rp);
  t.replan.time = get<double>(replan, "time", rp);
  t.replan.attempts = get<int>(replan, "attempts", rp);
  // Added with `on stall replan ahead`: absent in older IR files.
  t.replan.ahead = get_or<bool>(replan, "ahead", rp, false);
  t.replan.loc = read_loc(replan, "loc", rp);
  if (j.contains("on_limit")) {  // absent in older IR files: stop
    const json& on_limit = field(j, "on_limit", path);
    t.on_limit =
        read_listed_enum<LimitAction>(on_limit, "action", path + ".on_limit");
    t.on_limit_loc = read_loc(on_limit, "loc", path + ".on_limit");
  }
  const json& expectations = field(j, "expectations", path);
  for (std::size_t i = 0; i < expectations.size(); ++i) {
    t.expectations.push_back(read_expectation(
        expectations[i], fmt::format("{}.expectations[{}]", path, i)));
  }
  t.notes = get<std::vector<std::string>>(j, "notes", path);
  return t;
}

}  // namespace

std::string to_json(const Program& program) {
  const RobotRef& r = program.robot;
  json robot = {{"source", to_string(r.source)},
                {"name", r.name},
                {"tip", r.tip},
                {"dof", r.dof},
                {"joint_names", r.joint_names},
                {"loc", loc_json(r.loc)}};
  if (r.dh) robot["dh"] = dh_json(*r.dh);
  if (!r.acceleration_limits.empty())
    robot["acceleration_limits"] = r.acceleration_limits;
  if (!r.base_pose.isApprox(Eigen::Isometry3d::Identity(), 0.0))
    robot["base_pose"] = pose_json(r.base_pose);
  json scenes = json::array();
  for (const Scene& s : program.scenes) {
    json objects = json::array();
    for (const SceneObject& o : s.objects) objects.push_back(object_json(o));
    scenes.push_back(
        {{"name", s.name}, {"objects", objects}, {"loc", loc_json(s.loc)}});
  }
  json tasks = json::array();
  for (const Task& t : program.tasks) tasks.push_back(task_json(t));
  json out = {{"natmo_ir", 1},
              {"source", program.source},
              {"robot", robot},
              {"scenes", scenes},
              {"tasks", tasks}};
  // Only when there are any, so that other programs' IR reads as before.
  if (!program.sequences.empty()) {
    json sequences = json::array();
    for (const Sequence& s : program.sequences)
      sequences.push_back(sequence_json(s));
    out["sequences"] = sequences;
  }
  return out.dump(2) + "\n";
}

Program from_json(const std::string& json_text) {
  json j;
  try {
    j = json::parse(json_text);
  } catch (const json::parse_error& e) {
    throw std::runtime_error(std::string("IR JSON: not JSON: ") + e.what());
  }
  if (get<int>(j, "natmo_ir", "the document") != 1) {
    throw std::runtime_error("IR JSON: unsupported natmo_ir version");
  }
  Program p;
  p.source = get<std::string>(j, "source", "the document");
  const json& r = field(j, "robot", "the document");
  p.robot.source = read_listed_enum<RobotSource>(r, "source", "robot");
  p.robot.name = get<std::string>(r, "name", "robot");
  p.robot.tip = get<std::string>(r, "tip", "robot");
  p.robot.dof = get<int>(r, "dof", "robot");
  p.robot.joint_names =
      get<std::vector<std::string>>(r, "joint_names", "robot");
  p.robot.loc = read_loc(r, "loc", "robot");
  if (r.contains("dh")) p.robot.dh = read_dh(r.at("dh"), "robot.dh");
  p.robot.acceleration_limits =
      get_or<std::vector<double>>(r, "acceleration_limits", "robot", {});
  if (r.contains("base_pose"))
    p.robot.base_pose = read_pose(r, "base_pose", "robot");
  const json& scenes = field(j, "scenes", "the document");
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    const std::string sub = fmt::format("scenes[{}]", i);
    Scene s;
    s.name = get<std::string>(scenes[i], "name", sub);
    s.loc = read_loc(scenes[i], "loc", sub);
    const json& objects = field(scenes[i], "objects", sub);
    for (std::size_t k = 0; k < objects.size(); ++k) {
      s.objects.push_back(
          read_object(objects[k], fmt::format("{}.objects[{}]", sub, k)));
    }
    p.scenes.push_back(std::move(s));
  }
  const json& tasks = field(j, "tasks", "the document");
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    p.tasks.push_back(read_task(tasks[i], fmt::format("tasks[{}]", i)));
  }
  if (j.contains("sequences")) {
    const json& sequences = field(j, "sequences", "the document");
    for (std::size_t i = 0; i < sequences.size(); ++i) {
      p.sequences.push_back(
          read_sequence(sequences[i], fmt::format("sequences[{}]", i)));
    }
  }
  return p;
}

}  // namespace natmo::ir
