// Pinocchio's C++ kernels on a URDF, timed the way `cargo bench --bench dynamics` times
// idim's (the same states, one call at a time, median of repeated batches): the baseline
// of issue 15's ratios. Built and run by benches/pinocchio/run.sh against pip `pin`'s
// headers only (the model comes from model_to_cpp.py as C++, `MODEL_CPP`); not part of the
// test suite.
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

using namespace pinocchio;

#include MODEL_CPP

// The states of benches/dynamics.rs: x_k = 2 sin(0.618 (31 s + 17 k)), k < 3n.
static std::vector<Eigen::VectorXd> states(int n, int count) {
  std::vector<Eigen::VectorXd> xs;
  for (int s = 0; s < count; ++s) {
    Eigen::VectorXd x(3 * n);
    for (int k = 0; k < 3 * n; ++k) x[k] = std::sin((s * 31 + k * 17) * 0.618) * 2.0;
    xs.push_back(x);
  }
  return xs;
}

template <class F>
static double median_ns(F f) {
  const int batch = 20000;
  std::vector<double> per;
  for (int r = 0; r < 15; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < batch; ++i) f(i);
    auto t1 = std::chrono::steady_clock::now();
    per.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / batch);
  }
  std::sort(per.begin(), per.end());
  return per[per.size() / 2];
}

int main() {
  Model model;
  build_model(model);
  Data data(model);
  const int n = model.nv;
  auto xs = states(n, 64);
  volatile double sink = 0;
  auto q = [&](int i) { return xs[i % 64].segment(0, n); };
  auto v = [&](int i) { return xs[i % 64].segment(n, n); };
  auto a = [&](int i) { return xs[i % 64].segment(2 * n, n); };
  double t_rnea = median_ns([&](int i) { sink = sink + rnea(model, data, q(i), v(i), a(i))[0]; });
  double t_crba = median_ns([&](int i) { sink = sink + crba(model, data, q(i), Convention::WORLD)(0, 0); });
  double t_crba_local = median_ns([&](int i) { sink = sink + crba(model, data, q(i), Convention::LOCAL)(0, 0); });
  double t_aba = median_ns([&](int i) { sink = sink + aba(model, data, q(i), v(i), a(i), Convention::WORLD)[0]; });
  double t_reg = median_ns([&](int i) { sink = sink + computeJointTorqueRegressor(model, data, q(i), v(i), a(i))(0, 0); });
  // The IDM of the first state, to check against idim's on the same URDF (the model was read
  // right, and the kernels run on it).
  Eigen::VectorXd tau0 = rnea(model, data, q(0), v(0), a(0));
  std::printf("{\"tau_state0\": [");
  for (int k = 0; k < n; ++k) std::printf("%s%.12g", k ? ", " : "", tau0[k]);
  std::printf("], ");
  std::printf("\"dof\": %d, \"rnea_ns\": %.1f, \"crba_world_ns\": %.1f, \"crba_local_ns\": %.1f, \"aba_ns\": %.1f, \"regressor_ns\": %.1f}\n", n, t_rnea, t_crba, t_crba_local, t_aba, t_reg);
  return 0;
}
