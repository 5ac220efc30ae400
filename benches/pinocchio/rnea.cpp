// Pinocchio's C++ RNEA on fixed-base URDFs, for the ratios of benches/torque_python.py (built by
// build.sh). Usage: rnea NAME=URDF... Prints "<name>/rnea <ns per call>" (median of 15 batches
// of 20000 calls, at a random configuration, velocity and acceleration).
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
    pinocchio::urdf::buildModel(arg.substr(eq + 1), model);
    pinocchio::Data data(model);
    Eigen::VectorXd q = pinocchio::randomConfiguration(model);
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
