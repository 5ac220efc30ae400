// Pinocchio's C++ RNEA on URDFs, for the ratios of benches/torque_python.py and
// benches/humanoid_python.py (built by build.sh). Usage: rnea NAME=URDF... (NAME=free:URDF for
// a free-flyer base). Prints "<name>/rnea <ns per call>" (median of 15 batches of 20000 calls,
// at a random configuration, velocity and acceleration; a free-flyer base at its neutral pose).
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  for (int k = 1; k < argc; ++k) {
    std::string arg = argv[k];
    auto eq = arg.find('=');
    if (eq == std::string::npos) {
      std::fprintf(stderr, "usage: rnea NAME=URDF...\n");
      return 2;
    }
    pinocchio::Model model;
    std::string urdf = arg.substr(eq + 1);
    const bool free = urdf.rfind("free:", 0) == 0;
    if (free) {
      pinocchio::urdf::buildModel(urdf.substr(5), pinocchio::JointModelFreeFlyer(), model);
    } else {
      pinocchio::urdf::buildModel(urdf, model);
    }
    pinocchio::Data data(model);
    Eigen::VectorXd q;
    if (free) {
      // The free flyer's translation has no finite limits to draw from: joints only.
      Eigen::VectorXd lo = model.lowerPositionLimit, hi = model.upperPositionLimit;
      lo.head(7) = pinocchio::neutral(model).head(7);
      hi.head(7) = lo.head(7);
      q = pinocchio::randomConfiguration(model, lo, hi);
    } else {
      q = pinocchio::randomConfiguration(model);
    }
    Eigen::VectorXd v = Eigen::VectorXd::Random(model.nv);
    Eigen::VectorXd a = Eigen::VectorXd::Random(model.nv);
    using clock = std::chrono::steady_clock;
    const int reps = 20000;
    for (int i = 0; i < 2000; ++i) pinocchio::rnea(model, data, q, v, a);  // warm-up
    std::vector<double> batches;
    for (int b = 0; b < 15; ++b) {
      auto t0 = clock::now();
      for (int i = 0; i < reps; ++i) pinocchio::rnea(model, data, q, v, a);
      batches.push_back(std::chrono::duration<double, std::nano>(clock::now() - t0).count() / reps);
    }
    std::sort(batches.begin(), batches.end());
    std::printf("%s/rnea %.1f\n", arg.substr(0, eq).c_str(), batches[batches.size() / 2]);
  }
  return 0;
}
