// Pinocchio baseline for `scripts/compare-pinocchio.sh` (not part of the build, not a dependency).
// Prints JSON: ns per call (median of 15 repetitions) of CRBA, non-linear effects, the Coriolis
// matrix and the gravity vector on the same kind of random states as `flexjoint bench`.
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/parsers/urdf.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

using namespace pinocchio;

template <class F> double time_ns(F f, int calls) {
  std::vector<double> reps;
  for (int r = 0; r < 15; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < calls; ++k) f(k % 64);
    auto t1 = std::chrono::steady_clock::now();
    reps.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / calls);
  }
  std::sort(reps.begin(), reps.end());
  return reps[7];
}

int main(int argc, char** argv) {
  if (argc < 2) { std::fprintf(stderr, "usage: pinocchio_bench robot.urdf\n"); return 2; }
  Model model;
  pinocchio::urdf::buildModel(argv[1], model);
  model.gravity.linear(Eigen::Vector3d(0, 0, -9.81));
  Data data(model);
  std::vector<Eigen::VectorXd> q, v;
  unsigned long long x = 0x2545F4914F6CDD1DULL;
  auto next = [&]() { x ^= x << 13; x ^= x >> 7; x ^= x << 17; return double(x >> 11) / double(1ULL << 53) * 4.0 - 2.0; };
  for (int k = 0; k < 64; ++k) {
    Eigen::VectorXd a(model.nq), b(model.nv);
    for (int i = 0; i < model.nq; ++i) a[i] = next();
    for (int i = 0; i < model.nv; ++i) b[i] = next();
    q.push_back(a); v.push_back(b);
  }
  volatile double sink = 0;
  int calls = 200000;
  double crba_ns = time_ns([&](int k) { crba(model, data, q[k]); sink = data.M(0, 0); }, calls);
  double nle_ns = time_ns([&](int k) { nonLinearEffects(model, data, q[k], v[k]); sink = data.nle[0]; }, calls);
  double cor_ns = time_ns([&](int k) { computeCoriolisMatrix(model, data, q[k], v[k]); sink = data.C(0, 0); }, calls);
  double g_ns = time_ns([&](int k) { computeGeneralizedGravity(model, data, q[k]); sink = data.g[0]; }, calls);
  std::printf("{\"nq\": %d, \"crba\": %.2f, \"nle\": %.2f, \"coriolis\": %.2f, \"gravity\": %.2f}\n", model.nq, crba_ns, nle_ns, cor_ns, g_ns);
  return 0;
}
