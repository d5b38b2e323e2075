// IR printers: the text form is stable, the JSON form round-trips, and the
// validator catches broken IR.
#include <algorithm>
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>
#include <random>

#include "natmo/ir/ir.hpp"

namespace ir = natmo::ir;

namespace {

// A program with every map, potential and setting kind.
ir::Program sample_program() {
  ir::Program p;
  p.source = "reach.natmo";
  p.robot.source = ir::RobotSource::kDh;
  p.robot.name = "toy";
  p.robot.tip = "tool";
  p.robot.dof = 2;
  p.robot.joint_names = {"joint1", "joint2"};
  p.robot.loc = {"reach.natmo", 1, 1};
  natmo::ir::DhTable dh;
  dh.name = "toy";
  for (int i = 0; i < 2; ++i) {
    natmo::ir::DhRow row;
    row.a = 0.3;
    row.alpha = i == 0 ? -M_PI / 2 : 0.0;
    row.inertial.mass = 1.5;
    row.inertial.com = Eigen::Vector3d(0.1, 0, 0);
    row.inertial.inertia = Eigen::Matrix3d::Identity() * 0.02;
    row.lower = -2.0;
    row.upper = 2.0;
    natmo::ir::CollisionShape s;
    s.kind = natmo::ir::ShapeKind::kCapsule;
    s.radius = 0.04;
    s.length = 0.3;
    s.link = "link" + std::to_string(i + 1);
    s.body = i;
    row.collisions.push_back(s);
    dh.rows.push_back(row);
  }
  p.robot.dh = dh;

  ir::Scene scene;
  scene.name = "shelf";
  scene.loc = {"reach.natmo", 3, 1};
  ir::SceneObject box;
  box.name = "table";
  box.shape = ir::ObjectShape::kBox;
  box.pose.translation() = Eigen::Vector3d(0.5, 0, -0.02);
  box.size = Eigen::Vector3d(1.0, 1.2, 0.04);
  box.loc = {"reach.natmo", 4, 3};
  ir::SceneObject post;
  post.name = "post";
  post.shape = ir::ObjectShape::kCylinder;
  post.pose.translation() = Eigen::Vector3d(0.3, -0.3, 0.3);
  post.pose.linear() =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
  post.radius = 0.03;
  post.length = 0.6;
  ir::SceneObject ball;
  ball.name = "ball";
  ball.shape = ir::ObjectShape::kSphere;
  ball.pose.translation() = Eigen::Vector3d(0.45, 0.1, 0.3);
  ball.radius = 0.08;
  scene.objects = {box, post, ball};
  p.scenes.push_back(scene);

  ir::Task t;
  t.name = "reach";
  t.loc = {"reach.natmo", 8, 1};
  t.scene = "shelf";
  t.objects = scene.objects;
  t.start = Eigen::Vector2d(0.1, -M_PI / 4);
  {
    ir::Term term;
    term.name = "goal";
    term.statement = "goal";
    term.loc = {"reach.natmo", 10, 3};
    term.map.kind = ir::MapKind::kPoint;
    term.map.frame = "tip";
    term.map.frame_index = 3;
    term.map.body = 1;
    term.map.point = Eigen::Vector3d(0.1, 0, 0);
    term.potential.kind = ir::PotentialKind::kQuadratic;
    term.potential.target = Eigen::Vector3d(0.5, 0.2, 0.35);
    term.potential.stiffness = Eigen::Vector3d(300, 300, 300).asDiagonal();
    t.terms.push_back(term);
  }
  {
    ir::Term term;
    term.name = "orient";
    term.statement = "orient";
    term.map.kind = ir::MapKind::kOrientation;
    term.map.frame = "tip";
    term.map.frame_index = 3;
    term.map.body = 1;
    term.potential.kind = ir::PotentialKind::kOrientation;
    term.potential.rotation_stiffness = 10 * Eigen::Matrix3d::Identity();
    term.potential.target_rotation =
        Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    t.terms.push_back(term);
  }
  {
    ir::Term term;
    term.name = "avoid_link2_0_ball";
    term.statement = "avoid";
    term.map.kind = ir::MapKind::kDistance;
    term.map.collision = 1;
    term.map.sphere = 0;
    term.map.body = 1;
    term.map.radius = 0.05;
    term.map.link = "link2";
    term.map.object = 2;
    term.map.object_name = "ball";
    term.potential.kind = ir::PotentialKind::kFiras;
    term.potential.eta = 0.05;
    term.potential.rho0 = 0.12;
    t.terms.push_back(term);
  }
  {
    ir::Term term;
    term.name = "limits";
    term.statement = "limits";
    term.map.kind = ir::MapKind::kJoints;
    term.map.joints = {0, 1};
    term.potential.kind = ir::PotentialKind::kBarrier;
    term.potential.margin = 0.17;
    term.potential.gain = 2;
    term.potential.lower = Eigen::Vector2d(-2, -2);
    term.potential.upper = Eigen::Vector2d(2, 2);
    t.terms.push_back(term);
  }
  {
    ir::Term term;
    term.name = "wrist";
    term.statement = "potential";
    term.weight = 0.5;
    term.map.kind = ir::MapKind::kExpression;
    ir::TaskMap joints;
    joints.kind = ir::MapKind::kJoints;
    joints.joints = {0, 1};
    term.map.inputs = {joints};
    ir::ExprBuilder b(term.map.expr);
    const ir::NodeId q1 = b.variable("q[1]", 0, 1);
    term.map.expr.root =
        b.mul(b.constant(2.0),
              b.pow(b.sub(q1, b.constant(M_PI / 4)), b.constant(2.0)));
    b.differentiate();
    term.potential.kind = ir::PotentialKind::kExpression;
    t.terms.push_back(term);
  }
  {  // selections of pairs, one term per avoid statement
    ir::Term term;
    term.name = "avoid_scene";
    term.statement = "avoid";
    term.map.kind = ir::MapKind::kDistance;
    term.map.collision = ir::kAll;
    term.map.object = ir::kAll;
    term.map.pair_count = 24;
    term.potential.kind = ir::PotentialKind::kFiras;
    term.potential.eta = 0.05;
    term.potential.rho0 = 0.12;
    t.terms.push_back(term);
    term.name = "avoid_post";
    term.map.object = 1;
    term.map.object_name = "post";
    term.map.pair_count = 8;
    t.terms.push_back(term);
    term.name = "avoid_listed";
    term.map.collision = ir::kListed;
    term.map.collisions = {1};
    term.map.object = ir::kListed;
    term.map.objects = {0, 2};
    term.map.object_name.clear();
    term.map.pair_count = 8;
    t.terms.push_back(term);
  }
  t.damping = Eigen::Vector2d(30, 20).asDiagonal();
  t.gravity = ir::GravityMode::kCompensate;
  t.effort_limits = Eigen::Vector2d(87, 1e300);
  t.replan.enabled = true;
  t.replan.time = 2;
  ir::Expectation converged;
  converged.kind = ir::ExpectKind::kConverged;
  converged.within = 6.0;
  converged.tolerance = 0.001;
  converged.loc = {"reach.natmo", 20, 3};
  t.expectations.push_back(converged);
  ir::Expectation no_collision;
  no_collision.kind = ir::ExpectKind::kNoCollision;
  t.expectations.push_back(no_collision);
  p.tasks.push_back(t);
  return p;
}

}  // namespace

TEST_CASE("sample IR is valid", "[ir][print]") {
  const std::vector<std::string> problems = ir::validate(sample_program());
  for (const std::string& p : problems) UNSCOPED_INFO(p);
  CHECK(problems.empty());
}

TEST_CASE("IR text is stable", "[ir][print]") {
  const ir::Program p = sample_program();
  const std::string text = ir::to_text(p);
  CHECK(text == ir::to_text(sample_program()));
  CHECK(text.rfind("natmo-ir 1\n", 0) == 0);
  CHECK(text.find(
            "potential quadratic target [0.5, 0.2, 0.35] stiffness 300 * I3") !=
        std::string::npos);
  CHECK(text.find("map expression 2 * (q[1] - 0.7853981634)^2") !=
        std::string::npos);
  CHECK(text.find("d/dq[1] = 4 * (q[1] - 0.7853981634)") != std::string::npos);
  CHECK(text.find("@ reach.natmo:10:3") != std::string::npos);
  CHECK(
      text.find(
          "map distance every collision sphere to every scene object: 24 pairs\n") !=
      std::string::npos);
  CHECK(
      text.find(
          "map distance every collision sphere to object post (#1): 8 pairs\n") !=
      std::string::npos);
  CHECK(
      text.find(
          "map distance the spheres of collisions [1] to objects [0, 2]: 8 pairs\n") !=
      std::string::npos);
  // Printing what was read back from JSON gives the same text.
  CHECK(ir::to_text(ir::from_json(ir::to_json(p))) == text);
}

TEST_CASE("IR JSON round-trips exactly", "[ir][print]") {
  const ir::Program p = sample_program();
  const std::string json = ir::to_json(p);
  const ir::Program back = ir::from_json(json);
  CHECK(ir::to_json(back) == json);
  REQUIRE(back.tasks.size() == 1);
  CHECK(back.tasks[0].start == p.tasks[0].start);  // bit-exact numbers
  CHECK(back.tasks[0].terms[4].map.expr == p.tasks[0].terms[4].map.expr);
  const ir::TaskMap& listed = back.tasks[0].terms[7].map;
  CHECK(listed.collision == ir::kListed);
  CHECK(listed.collisions == std::vector<int>{1});
  CHECK(listed.object == ir::kListed);
  CHECK(listed.objects == std::vector<int>{0, 2});
  CHECK(listed.pair_count == 8);
  CHECK(back.tasks[0].terms[5].map.object == ir::kAll);
  CHECK(
      back.tasks[0].objects[1].pose.isApprox(p.tasks[0].objects[1].pose, 0.0));
  REQUIRE(back.robot.dh.has_value());
  CHECK(back.robot.dh->rows[0].alpha == p.robot.dh->rows[0].alpha);
}

TEST_CASE("replan ahead prints, round-trips and is validated", "[ir][print]") {
  ir::Program p = sample_program();
  const std::string plain = ir::to_text(p);
  CHECK(plain.find("  on stall replan planner rrtconnect time 2 attempts 3") !=
        std::string::npos);
  CHECK_FALSE(ir::from_json(ir::to_json(p)).tasks[0].replan.ahead);
  p.tasks[0].replan.ahead = true;
  const std::string text = ir::to_text(p);
  CHECK(text.find(
            "  on stall replan ahead planner rrtconnect time 2 attempts 3") !=
        std::string::npos);
  const std::string json = ir::to_json(p);
  const ir::Program back = ir::from_json(json);
  CHECK(back.tasks[0].replan.ahead);
  CHECK(ir::to_json(back) == json);
  CHECK(ir::to_text(back) == text);
  // IR files from before `ahead`: absent means false.
  nlohmann::json j = nlohmann::json::parse(json);
  j["tasks"][0]["replan"].erase("ahead");
  CHECK_FALSE(ir::from_json(j.dump()).tasks[0].replan.ahead);
  // Validation: `ahead` belongs to an enabled replan.
  const size_t before = ir::validate(p).size();
  p.tasks[0].replan.enabled = false;
  const std::vector<std::string> problems = ir::validate(p);
  REQUIRE(problems.size() == before + 1);
  CHECK(std::count_if(problems.begin(), problems.end(), [](const auto& m) {
          return m.find("replan ahead") != std::string::npos;
        }) == 1);
}

TEST_CASE("IR JSON reader names what is wrong", "[ir][print]") {
  CHECK_THROWS_WITH(ir::from_json("{"), Catch::Contains("not JSON"));
  CHECK_THROWS_WITH(ir::from_json(R"({"natmo_ir": 1})"),
                    Catch::Contains("missing field 'source'"));
  std::string json = ir::to_json(sample_program());
  const std::string key = "\"kind\": \"quadratic\"";
  const auto at = json.find(key);
  REQUIRE(at != std::string::npos);
  json.replace(at, key.size(), "\"kind\": \"cubic\"");
  CHECK_THROWS_WITH(ir::from_json(json),
                    Catch::Contains("tasks[0].terms[0].potential") &&
                        Catch::Contains("unknown value 'cubic'"));
}

TEST_CASE("validator reports broken IR", "[ir][print]") {
  ir::Program p = sample_program();
  p.tasks[0].start = Eigen::Vector3d::Zero();
  p.tasks[0].terms[0].potential.stiffness(0, 0) = -1.0;
  p.tasks[0].terms[2].map.object = ir::kAll;    // a pair needs an object
  p.tasks[0].terms[5].map.pair_count = -1;      // a selection not counted
  p.tasks[0].terms[7].map.objects = {0, 3};     // object 3 of 3
  p.tasks[0].terms[7].map.collisions = {1, 1};  // listed twice
  const std::vector<std::string> problems = ir::validate(p);
  for (const std::string& problem : problems) UNSCOPED_INFO(problem);
  REQUIRE(problems.size() == 6);
  CHECK(problems[0].find("start has 3 entries") != std::string::npos);
  CHECK(problems[1].find("term goal: stiffness is not SPD") !=
        std::string::npos);
  CHECK(problems[2].find("term avoid_link2_0_ball: object -1 out of range") !=
        std::string::npos);
  CHECK(problems[3].find("term avoid_scene: pairs not counted") !=
        std::string::npos);
  CHECK(problems[4].find("term avoid_listed: collision 1 listed twice") !=
        std::string::npos);
  CHECK(problems[5].find("term avoid_listed: object 3 out of range") !=
        std::string::npos);
}

TEST_CASE("every expectation kind prints and round-trips through JSON",
          "[ir][print][expect]") {
  ir::Program p = sample_program();
  auto& list = p.tasks[0].expectations;
  auto add = [&](ir::ExpectKind kind, const std::string& text) {
    ir::Expectation e;
    e.kind = kind;
    e.text = text;
    e.loc = {"reach.natmo", 30 + static_cast<int>(list.size()), 3};
    list.push_back(e);
    return &list.back();
  };
  auto* sampled = add(ir::ExpectKind::kConverged, "expect converged ...");
  sampled->within = 8;
  sampled->tolerance = 0.001;
  sampled->random_starts = 100;
  sampled->within_limits = true;
  sampled->seed = 18446744073709551615ull;  // the largest seed survives JSON
  add(ir::ExpectKind::kNoCollision, "expect no collision ...")->random_starts =
      20;
  add(ir::ExpectKind::kStalled, "expect stalled as saddle")->stall_class =
      natmo::ir::StallClass::kSaddle;
  add(ir::ExpectKind::kStalled, "expect stalled");
  add(ir::ExpectKind::kEnergyNonincreasing, "expect energy nonincreasing");
  add(ir::ExpectKind::kEnergyNonincreasing, "... tolerance 1e-9")->tolerance =
      1e-9;
  add(ir::ExpectKind::kReplans, "expect replans <= 2")->max_replans = 2;
  add(ir::ExpectKind::kStatus, "expect status planner_timeout")->status =
      natmo::ir::RunStatus::kPlannerTimeout;
  auto* near = add(ir::ExpectKind::kFinalQNear, "expect final q near ...");
  near->q_near = Eigen::Vector2d(0.1, -0.7853981633974483);
  near->tolerance = 0.01;
  add(ir::ExpectKind::kMaxTorque, "expect max torque <= 87")->max_torque = 87;

  const std::string text = ir::to_text(p);
  for (
      const char* line : {
          "  expect converged within 8 tolerance 0.001 from 100 random starts within limits seed 18446744073709551615  @ reach.natmo:32:3\n",
          "  expect no_collision from 20 random starts seed 0  @ reach.natmo:33:3\n",
          "  expect stalled as saddle  @ reach.natmo:34:3\n",
          "  expect stalled as any  @ reach.natmo:35:3\n",
          "  expect energy_nonincreasing tolerance default  @ reach.natmo:36:3\n",
          "  expect energy_nonincreasing tolerance 1e-09  @ reach.natmo:37:3\n",
          "  expect replans <= 2  @ reach.natmo:38:3\n",
          "  expect status planner_timeout  @ reach.natmo:39:3\n",
          "  expect final_q_near [0.1, -0.7853981634] tolerance 0.01  @ reach.natmo:40:3\n",
          "  expect max_torque <= 87  @ reach.natmo:41:3\n",
      }) {
    INFO(line);
    CHECK(text.find(line) != std::string::npos);
  }
  const std::string json = ir::to_json(p);
  const ir::Program back = ir::from_json(json);
  CHECK(ir::to_json(back) == json);
  CHECK(ir::to_text(back) == text);
  const auto& got = back.tasks[0].expectations;
  REQUIRE(got.size() == list.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    INFO("expectation " << i);
    CHECK(got[i].kind == list[i].kind);
    CHECK(got[i].within == list[i].within);
    CHECK(got[i].tolerance == list[i].tolerance);
    CHECK(got[i].stall_class == list[i].stall_class);
    CHECK(got[i].status == list[i].status);
    CHECK(got[i].max_replans == list[i].max_replans);
    CHECK(got[i].q_near == list[i].q_near);  // bit-exact
    CHECK(got[i].max_torque == list[i].max_torque);
    CHECK(got[i].random_starts == list[i].random_starts);
    CHECK(got[i].within_limits == list[i].within_limits);
    CHECK(got[i].seed == list[i].seed);
    CHECK(got[i].text == list[i].text);
    CHECK(got[i].loc.str() == list[i].loc.str());
  }
}

TEST_CASE("IR JSON without the newer expectation fields still reads",
          "[ir][print][expect]") {
  nlohmann::json j = nlohmann::json::parse(ir::to_json(sample_program()));
  for (auto& e : j["tasks"][0]["expectations"]) {
    for (const char* key :
         {"stall_class", "status", "max_replans", "q_near", "max_torque",
          "random_starts", "within_limits", "seed", "text"}) {
      REQUIRE(e.erase(key) == 1);
    }
  }
  const ir::Program back = ir::from_json(j.dump());
  REQUIRE(back.tasks[0].expectations.size() == 2);
  CHECK(back.tasks[0].expectations[0].within == 6.0);
  CHECK(back.tasks[0].expectations[0].random_starts == 0);
  CHECK(back.tasks[0].expectations[0].text.empty());
}

TEST_CASE("plant stops and friction print and round-trip with their places",
          "[ir][print][payload]") {
  ir::Program p = sample_program();
  CHECK(ir::to_json(p).find("plant_stops") == std::string::npos);
  CHECK(ir::to_text(p).find("plant stops") == std::string::npos);
  p.tasks[0].plant_stops = ir::SourceLoc{"reach.natmo", 13, 3};
  p.tasks[0].plant_friction = ir::SourceLoc{"reach.natmo", 14, 3};
  const std::string text = ir::to_text(p);
  CHECK(text.find("  plant stops  @ reach.natmo:13:3\n") != std::string::npos);
  CHECK(text.find("  plant friction  @ reach.natmo:14:3\n") !=
        std::string::npos);
  const std::string json = ir::to_json(p);
  const ir::Program back = ir::from_json(json);
  CHECK(ir::to_json(back) == json);
  REQUIRE(back.tasks[0].plant_stops);
  REQUIRE(back.tasks[0].plant_friction);
  CHECK(back.tasks[0].plant_stops->str() == "reach.natmo:13:3");
  CHECK(back.tasks[0].plant_friction->str() == "reach.natmo:14:3");
  nlohmann::json j = nlohmann::json::parse(json);
  j["tasks"][0]["plant_stops"] = true;  // an object with its place
  CHECK_THROWS_WITH(ir::from_json(j.dump()), Catch::Contains("plant_stops"));
}

TEST_CASE("a plant payload prints, round-trips and is validated",
          "[ir][print][payload]") {
  ir::Program p = sample_program();
  // Without one, the JSON has no field for it (older IR reads the same).
  CHECK(ir::to_json(p).find("plant_payload") == std::string::npos);
  CHECK_FALSE(ir::from_json(ir::to_json(p)).tasks[0].plant_payload);

  ir::PlantPayload payload;
  payload.mass = 2.5;
  payload.com = Eigen::Vector3d(0.0, 0.01, 0.05);
  payload.inertia = Eigen::Vector3d(0.004, 0.004, 0.002).asDiagonal();
  payload.loc = {"reach.natmo", 12, 3};
  p.tasks[0].plant_payload = payload;
  const std::string text = ir::to_text(p);
  CHECK(
      text.find(
          "plant payload mass 2.5 com [0, 0.01, 0.05] inertia diag(0.004, 0.004, 0.002)  @ reach.natmo:12:3") !=
      std::string::npos);

  const std::string json = ir::to_json(p);
  const ir::Program back = ir::from_json(json);
  CHECK(ir::to_json(back) == json);
  REQUIRE(back.tasks[0].plant_payload);
  CHECK(back.tasks[0].plant_payload->mass == 2.5);
  CHECK(back.tasks[0].plant_payload->com == payload.com);
  CHECK(back.tasks[0].plant_payload->inertia == payload.inertia);
  CHECK(back.tasks[0].plant_payload->loc.str() == "reach.natmo:12:3");
  CHECK(ir::validate(back).empty());

  nlohmann::json j = nlohmann::json::parse(json);
  j["tasks"][0]["plant_payload"]["mass"] = -1.0;
  CHECK_THROWS_WITH(ir::from_json(j.dump()),
                    Catch::Contains("tasks[0].plant_payload.mass") &&
                        Catch::Contains("must be positive"));
  j["tasks"][0]["plant_payload"]["mass"] = 1.0;
  j["tasks"][0]["plant_payload"]["inertia"] = {{1.0, 0.0}, {0.0, 1.0}};
  CHECK_THROWS_WITH(ir::from_json(j.dump()),
                    Catch::Contains("plant_payload.inertia must be 3x3"));

  p.tasks[0].plant_payload->mass = 0.0;
  const std::vector<std::string> problems = ir::validate(p);
  REQUIRE(problems.size() == 1);
  CHECK(problems[0].find("plant payload mass 0 must be positive") !=
        std::string::npos);
}
