// flexjoint's generated M, n, C, g (its C library, generate --c-api) against Pinocchio's
// crba, nonLinearEffects, computeCoriolisMatrix and computeGeneralizedGravity on the same
// URDF, timed in this one process by scripts/paired_timing.h: the same 64 states uniform in
// [-2, 2], warm-up, interleaved rounds, the median, min and max of the rounds' ratios
// flexjoint / Pinocchio. Built by scripts/compare-pinocchio.sh with -DROBOT_H='"ur5.h"'
// -DFJ(x)=ur5_##x. Usage: pinocchio_bench robot.urdf SECONDS ROUNDS -> one line of JSON.
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/parsers/urdf.hpp>
#include <cstdio>
#include <cstdlib>
#include <vector>
extern "C" {
#include ROBOT_H
}
#include "paired_timing.h"

using namespace pinocchio;

static Model model;
static Data* data;
static std::vector<Eigen::VectorXd> q, v;
static double out[32 * 32];
static volatile double sink;

static void pin_M(int k) { crba(model, *data, q[k]); sink = data->M(0, 0); }
static void pin_n(int k) { nonLinearEffects(model, *data, q[k], v[k]); sink = data->nle[0]; }
static void pin_C(int k) { computeCoriolisMatrix(model, *data, q[k], v[k]); sink = data->C(0, 0); }
static void pin_g(int k) { computeGeneralizedGravity(model, *data, q[k]); sink = data->g[0]; }
static void fj_M(int k) { FJ(mass_matrix)(q[k].data(), out); sink = out[0]; }
static void fj_n(int k) { FJ(nonlinear_effects)(q[k].data(), v[k].data(), out); sink = out[0]; }
static void fj_C(int k) { FJ(coriolis_matrix)(q[k].data(), v[k].data(), out); sink = out[0]; }
static void fj_g(int k) { FJ(gravity_torque)(q[k].data(), out); sink = out[0]; }

int main(int argc, char** argv) {
  if (argc != 4) { std::fprintf(stderr, "usage: pinocchio_bench robot.urdf SECONDS ROUNDS\n"); return 2; }
  pinocchio::urdf::buildModel(argv[1], model);
  model.gravity.linear(Eigen::Vector3d(0, 0, -9.81));
  Data d(model);
  data = &d;
  if (model.nq != model.nv || model.nv > 32) { std::fprintf(stderr, "pinocchio_bench: nq != nv or too many joints\n"); return 1; }
  // Joint order: flexjoint's is depth-first in file order, as Pinocchio's for these chains
  // (the script checks the values before timing).
  unsigned long long x = 0x2545F4914F6CDD1DULL;
  auto next = [&]() { x ^= x << 13; x ^= x >> 7; x ^= x << 17; return double(x >> 11) / double(1ULL << 53) * 4.0 - 2.0; };
  for (int k = 0; k < PT_STATES; ++k) {
    Eigen::VectorXd a(model.nq), b(model.nv);
    for (int i = 0; i < model.nq; ++i) a[i] = next();
    for (int i = 0; i < model.nv; ++i) b[i] = next();
    q.push_back(a); v.push_back(b);
  }
  // Value check at the first state: M and g agree before anything is timed.
  crba(model, d, q[0]);
  d.M.triangularView<Eigen::StrictlyLower>() = d.M.transpose().triangularView<Eigen::StrictlyLower>();
  FJ(mass_matrix)(q[0].data(), out);
  double worst = 0;
  for (int i = 0; i < model.nv; ++i)
    for (int j = 0; j < model.nv; ++j) worst = std::max(worst, std::abs(out[i * model.nv + j] - d.M(i, j)));
  computeGeneralizedGravity(model, d, q[0]);
  FJ(gravity_torque)(q[0].data(), out);
  for (int i = 0; i < model.nv; ++i) worst = std::max(worst, std::abs(out[i] - d.g[i]) / 10.0);
  if (worst > 1e-9) { std::fprintf(stderr, "pinocchio_bench: values differ by %g; not timing different functions\n", worst); return 1; }
  double seconds = std::atof(argv[2]);
  int rounds = std::atoi(argv[3]);
  std::printf("{\"a\": \"flexjoint\", \"b\": \"pinocchio\", \"value_check\": %.3g, \"functions\": {", worst);
  pt_pair("M", fj_M, pin_M, seconds / 4, rounds, 1);
  pt_pair("n", fj_n, pin_n, seconds / 4, rounds, 0);
  pt_pair("C", fj_C, pin_C, seconds / 4, rounds, 0);
  pt_pair("g", fj_g, pin_g, seconds / 4, rounds, 0);
  std::printf("}}\n");
  return 0;
}
