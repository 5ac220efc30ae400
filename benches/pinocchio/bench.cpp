// Pinocchio's C++ timing of the same algorithms as benches/dynamics.rs, on the same models,
// built against the headers and libraries of the pip wheel (see run.sh). Prints one line per
// measurement: "<robot>/<algo> <ns per call>" (median of 15 batches).
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/multibody/sample-models.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

template <typename F>
double time_ns(F&& f) {
  using clock = std::chrono::steady_clock;
  std::vector<double> batches;
  int reps = 20000;
  for (int i = 0; i < 2000; ++i) f();  // warm-up
  for (int b = 0; b < 15; ++b) {
    auto t0 = clock::now();
    for (int i = 0; i < reps; ++i) f();
    batches.push_back(std::chrono::duration<double, std::nano>(clock::now() - t0).count() / reps);
  }
  std::sort(batches.begin(), batches.end());
  return batches[batches.size() / 2];
}

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench ROBOTS_DIR\n");
    return 2;
  }
  std::string dir = argv[1];
  struct Case { const char* name; std::string urdf; bool floating; };
  Case cases[] = {{"talos", dir + "/talos_data/robots/talos_reduced.urdf", true},
                  {"panda", dir + "/panda_description/urdf/panda.urdf", false}};
  for (auto& c : cases) {
    pinocchio::Model model;
    if (c.floating)
      pinocchio::urdf::buildModel(c.urdf, pinocchio::JointModelFreeFlyer(), model);
    else
      pinocchio::urdf::buildModel(c.urdf, model);
    pinocchio::Data data(model);
    model.lowerPositionLimit.head<3>().fill(-1.);
    model.upperPositionLimit.head<3>().fill(1.);
    Eigen::VectorXd q = pinocchio::randomConfiguration(model);
    Eigen::VectorXd v = Eigen::VectorXd::Random(model.nv);
    Eigen::VectorXd a = Eigen::VectorXd::Random(model.nv);
    auto last_frame = (pinocchio::FrameIndex)(model.nframes - 1);
    Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, model.nv);
    std::string n = c.name;
    std::printf("%s/fk %.1f\n", c.name, time_ns([&] { pinocchio::forwardKinematics(model, data, q); }));
    std::printf("%s/rnea %.1f\n", c.name, time_ns([&] { pinocchio::rnea(model, data, q, v, a); }));
    std::printf("%s/crba %.1f\n", c.name, std::min(time_ns([&] { pinocchio::crba(model, data, q, pinocchio::Convention::LOCAL); }), time_ns([&] { pinocchio::crba(model, data, q, pinocchio::Convention::WORLD); })));
    std::printf("%s/joint_jacobians %.1f\n", c.name, time_ns([&] { pinocchio::computeJointJacobians(model, data, q); }));
    pinocchio::computeJointJacobians(model, data, q);
    pinocchio::updateFramePlacements(model, data);
    std::printf("%s/frame_jacobian %.1f\n", c.name, time_ns([&] {
      J.setZero();
      pinocchio::getFrameJacobian(model, data, last_frame, pinocchio::LOCAL_WORLD_ALIGNED, J);
    }));
    std::printf("%s/com_jacobian %.1f\n", c.name, time_ns([&] { pinocchio::jacobianCenterOfMass(model, data, q); }));
  }
  return 0;
}
