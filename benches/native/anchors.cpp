// Native anchors for docs/performance.md (issue 16): pinocchio's ABA, RNEA and CRBA (its header
// templates, compiled here with -O3 -march=native, as the anchors) and MuJoCo's RK4
// `mj_step` (the mujoco wheel's prebuilt library) on exo's own default arm.
//
//   anchors PIN_MODEL.txt ARM.urdf [reps] [calls]
//
// PIN_MODEL.txt is the pinocchio model of ARM.urdf saved by pinocchio's Python binding
// (`pin.buildModelFromXML(urdf).saveToText(path)`, done by run.py): loading it with the
// header-only boost text archive keeps every algorithm instantiated in this translation unit with
// this file's flags, instead of linking the wheel's precompiled (portable) instantiations.
// ARM.urdf is compiled by MuJoCo as in benches/python/anchors.py.
//
// Prints, per operation, the median over `reps` repetitions of the wall time per call (ns) over
// `calls` calls cycling through 256 seeded states, and M(q) of both libraries at one fixed q so the
// driver can check that the arm is the same as exo's.
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>

#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

namespace {

// Keeps the compiler from dropping a result it can see is unused.
template <typename T> inline void keep(T const &value) { asm volatile("" : : "r,m"(value) : "memory"); }

// Median over `reps` of the ns per call of `body(k)` called `calls` times, k = 0..calls-1.
template <typename F> double median_ns(int reps, int calls, F &&body) {
  std::vector<double> per_call;
  for (int k = 0; k < calls / 10; ++k) body(k);  // warm-up
  for (int r = 0; r < reps; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < calls; ++k) body(k);
    auto t1 = std::chrono::steady_clock::now();
    per_call.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / calls);
  }
  std::nth_element(per_call.begin(), per_call.begin() + reps / 2, per_call.end());
  return per_call[reps / 2];
}

}  // namespace

int main(int argc, char **argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s PIN_MODEL.txt ARM.urdf [reps] [calls]\n", argv[0]);
    return 2;
  }
  int reps = argc > 3 ? std::atoi(argv[3]) : 31;
  int calls = argc > 4 ? std::atoi(argv[4]) : 100000;
  if (reps < 1 || calls < 10) {
    std::fprintf(stderr, "reps: expected >= 1, calls: expected >= 10, got %d and %d\n", reps, calls);
    return 2;
  }

  // ---- pinocchio ----
  pinocchio::Model model;
  model.loadFromText(argv[1]);
  pinocchio::Data data(model);
  const int nq = model.nq, nv = model.nv;
  std::mt19937_64 rng(2026);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), torque(-5.0, 5.0);
  std::vector<Eigen::VectorXd> qs, vs, taus;
  for (int i = 0; i < 256; ++i) {
    Eigen::VectorXd q(nq), v(nv), tau(nv);
    for (int j = 0; j < nq; ++j) q[j] = unit(rng);
    for (int j = 0; j < nv; ++j) v[j] = unit(rng), tau[j] = torque(rng);
    qs.push_back(q), vs.push_back(v), taus.push_back(tau);
  }
  std::printf("pinocchio %s nq %d\n", PINOCCHIO_VERSION, nq);
  std::printf("time pin_aba_ns %.2f\n", median_ns(reps, calls, [&](int k) {
                keep(pinocchio::aba(model, data, qs[k & 255], vs[k & 255], taus[k & 255]).data());
              }));
  std::printf("time pin_rnea_ns %.2f\n", median_ns(reps, calls, [&](int k) {
                keep(pinocchio::rnea(model, data, qs[k & 255], vs[k & 255], taus[k & 255]).data());
              }));
  std::printf("time pin_crba_ns %.2f\n", median_ns(reps, calls, [&](int k) {
                keep(pinocchio::crba(model, data, qs[k & 255]).data());
              }));

  // M(q) at the fixed configuration the driver also gives exo.
  Eigen::VectorXd q0(nq);
  for (int j = 0; j < nq; ++j) q0[j] = 0.3 - 0.2 * j;
  pinocchio::crba(model, data, q0);
  data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose().triangularView<Eigen::StrictlyLower>();
  for (int i = 0; i < nv; ++i)
    for (int j = 0; j < nv; ++j) std::printf("M pin %d %d %.17g\n", i, j, data.M(i, j));

  // ---- MuJoCo ----
  char err[1000] = "";
  mjModel *m = mj_loadXML(argv[2], nullptr, err, sizeof err);
  if (!m) {
    std::fprintf(stderr, "MuJoCo could not load %s: %s\n", argv[2], err);
    return 1;
  }
  m->opt.timestep = 1e-3;
  m->opt.integrator = mjINT_RK4;
  mjData *d = mj_makeData(m);
  std::printf("mujoco %s nq %d\n", mj_versionString(), m->nq);
  // Steps from rest at q = 0 with zero control, as benches/python/anchors.py's rollout; reset
  // every 1000 steps so a run stays near the start state (the arm swings under gravity).
  std::printf("time mj_step_rk4_ns %.2f\n", median_ns(reps, calls / 10, [&](int k) {
                if (k % 1000 == 0) mj_resetData(m, d);
                mj_step(m, d);
                keep(d->qpos[0]);
              }));
  for (int j = 0; j < m->nq; ++j) d->qpos[j] = q0[j];
  mj_forward(m, d);
  std::vector<mjtNum> full(m->nv * m->nv);
  mj_fullM(m, d, full.data());
  for (int i = 0; i < m->nv; ++i)
    for (int j = 0; j < m->nv; ++j) std::printf("M mj %d %d %.17g\n", i, j, full[i * m->nv + j]);
  mj_deleteData(d);
  mj_deleteModel(m);
  return 0;
}
