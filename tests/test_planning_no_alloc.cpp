// CollisionChecker::valid() and first_contact() do not allocate after
// construction (the planner calls them thousands of times per plan). Global
// operator new and (on glibc) malloc are replaced by counting versions, so
// this test has its own executable.
#include <catch2/catch.hpp>

#include "counting_allocator.hpp"

#include <random>

#include "natmo/planning/planning.hpp"
#include "natmo/model/robots.hpp"

TEST_CASE("valid() and first_contact() do not allocate") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  std::vector<natmo::Solid> objects = {
      natmo::Solid::sphere({0.45, 0.2, 0.5}, 0.12),
      natmo::Solid::box(
          Eigen::Isometry3d(Eigen::Translation3d(0.5, -0.4, 0.15)),
          {0.4, 0.3, 0.3}),
      natmo::Solid::sphere({0.0, 0.0, 1.2}, 0.2)};
  natmo::CollisionChecker checker(model, objects, {.margin = 0.01});
  // The states first: generating them allocates.
  std::mt19937 rng(5);
  std::vector<Eigen::VectorXd> states;
  for (int k = 0; k < 500; ++k) {
    Eigen::VectorXd q(model.dof());
    for (int i = 0; i < model.dof(); ++i) {
      std::uniform_real_distribution<double> u(model.joints[i].lower,
                                               model.joints[i].upper);
      q[i] = u(rng);
    }
    states.push_back(q);
  }
  int valid = 0, contacts = 0;
  g_allocations = 0;
  g_counting = true;
  for (const Eigen::VectorXd& q : states) {
    valid += checker.valid(q) ? 1 : 0;
    contacts += checker.first_contact(q).kind != natmo::Contact::Kind::kNone;
  }
  g_counting = false;
  const long during = g_allocations.load();
  // The counter counts: a vector of states allocates.
  g_allocations = 0;
  g_counting = true;
  std::vector<Eigen::VectorXd> copy = states;
  g_counting = false;
  CHECK(g_allocations.load() > 0);
  CHECK(during == 0);
  CHECK(valid > 0);
  CHECK(contacts > 0);
  CHECK(valid + contacts == 500);
}
