// Cost of the needle EKF's hot path at the Aurora rate (40 Hz, dt = 25 ms).
// Baselines measured in the same run:
//  - real time: the "sim_s" counter of the cycle benchmarks is simulated seconds of
//    40 Hz filtering per second of CPU, i.e. the real-time factor;
//  - a naive update: the textbook dynamic-size Eigen implementation (MatrixXd, explicit
//    S^-1, short-form P update), i.e. what the fixed-size Joseph-form code replaces.
#include <vector>

#include <benchmark/benchmark.h>
#include <Eigen/Dense>

#include "estimation/needle_ekf/ekf.hpp"
#include "models/needle/needle_model.hpp"

namespace {

using namespace pliant::estimation;
namespace nm = pliant::needle;

constexpr double kKappa = 1.0 / 0.121;
constexpr double kDt = 0.025;
constexpr double kU1 = 1e-3;
constexpr int kTrack = 1024;  // samples per simulated insertion before the filter restarts

State start() {
  State q;
  q << 0, 0, 0, 3 * kDegToRad, 5 * kDegToRad, 5 * kDegToRad;
  return q;
}

// Noise-free 25 ms samples of a steady insertion with slow spin; the filter sees a
// realistic trajectory and innovations stay inside the gate.
std::vector<Measurement> track(MeasurementType type) {
  std::vector<Measurement> zs;
  State q = start();
  for (int k = 0; k < kTrack; ++k) {
    q = nm::propagate(q, kKappa, kU1 * kDt, 0.2 * kDt);
    zs.push_back(type == MeasurementType::kPositionAxis5Dof
                     ? Measurement::PositionAxis(q.head<3>(), nm::heading(q))
                     : Measurement::PositionEuler(q.head<3>(), q.tail<3>()));
  }
  return zs;
}

void restart(benchmark::State& state, NeedleEkf& ekf) {
  state.PauseTiming();
  ekf.reset(start());
  state.ResumeTiming();
}

void BM_Predict(benchmark::State& state) {
  NeedleEkf ekf;
  ekf.reset(start());
  int k = 0;
  for (auto _ : state) {
    ekf.predict(kU1, 0.2, kKappa, kDt);
    benchmark::DoNotOptimize(ekf.covariance().data());
    if (++k == kTrack) {
      k = 0;
      restart(state, ekf);
    }
  }
}
BENCHMARK(BM_Predict);

void cycle(benchmark::State& state, MeasurementType type, const NeedleEkfOptions& options = NeedleEkfOptions{}) {
  const std::vector<Measurement> zs = track(type);
  NeedleEkf ekf(options);
  ekf.reset(start());
  int k = 0;
  std::int64_t accepted = 0;
  for (auto _ : state) {
    ekf.predict(kU1, 0.2, kKappa, kDt);
    accepted += ekf.update(zs[k]).accepted;
    if (++k == kTrack) {
      k = 0;
      restart(state, ekf);
    }
  }
  if (accepted != state.iterations()) state.SkipWithError("an update was refused");
  // Each iteration covers one 25 ms tracker period: rate of simulated seconds.
  state.counters["sim_s"] = benchmark::Counter(static_cast<double>(state.iterations()) * kDt,
                                               benchmark::Counter::kIsRate);
}

void BM_Cycle5Dof(benchmark::State& state) { cycle(state, MeasurementType::kPositionAxis5Dof); }
void BM_Cycle6Dof(benchmark::State& state) { cycle(state, MeasurementType::kPositionEuler6Dof); }
BENCHMARK(BM_Cycle5Dof);
BENCHMARK(BM_Cycle6Dof);

// The deployment's configurations: the coil 5 mm behind the tip (shaft-history model), and
// the same with the curvature state (7 states). The samples are the tip's, so the filter
// sees a small consistent offset; the gate still accepts them all.
NeedleEkfOptions deployment_options(bool curvature_state) {
  NeedleEkfOptions o;
  o.coil_offset = 0.005;
  o.estimate_curvature = curvature_state;
  o.gate_enabled = false;
  return o;
}
void BM_Cycle5DofCoilOffset(benchmark::State& state) {
  cycle(state, MeasurementType::kPositionAxis5Dof, deployment_options(false));
}
void BM_Cycle5DofCoilOffsetCurvatureState(benchmark::State& state) {
  cycle(state, MeasurementType::kPositionAxis5Dof, deployment_options(true));
}
BENCHMARK(BM_Cycle5DofCoilOffset);
BENCHMARK(BM_Cycle5DofCoilOffsetCurvatureState);

// Update alone: the prior is restored every iteration so each update sees the same P;
// BM_CopyFilter is the cost of that restore, to subtract.
void BM_Update5Dof(benchmark::State& state) {
  NeedleEkf prior;
  prior.reset(start());
  prior.predict(kU1, 0.2, kKappa, kDt);
  const Measurement z = track(MeasurementType::kPositionAxis5Dof).front();
  for (auto _ : state) {
    NeedleEkf ekf = prior;
    benchmark::DoNotOptimize(ekf.update(z));
  }
}
BENCHMARK(BM_Update5Dof);

void BM_CopyFilter(benchmark::State& state) {
  NeedleEkf prior;
  prior.reset(start());
  for (auto _ : state) {
    NeedleEkf ekf = prior;
    benchmark::DoNotOptimize(ekf.covariance().data());
  }
}
BENCHMARK(BM_CopyFilter);

// Naive baseline: same 5-DOF algebra with heap matrices, inverse and P = (I - K H) P.
void BM_Update5DofNaiveDynamic(benchmark::State& state) {
  NeedleEkf prior;
  prior.reset(start());
  prior.predict(kU1, 0.2, kKappa, kDt);
  const Measurement z = track(MeasurementType::kPositionAxis5Dof).front();
  const NeedleEkf::Options& o = prior.options();
  for (auto _ : state) {
    Eigen::VectorXd q = prior.state();
    Eigen::MatrixXd P = prior.covariance();
    const Eigen::Vector3d a_hat = nm::heading(prior.state());
    const TangentBasis B = tangent_basis(a_hat);
    Eigen::VectorXd nu(5);
    nu.head(3) = z.position - q.head(3);
    nu.tail(2) = axis_residual(a_hat, B, z.axis.normalized());
    const Eigen::MatrixXd H = position_axis_jacobian(prior.state(), B);
    Eigen::MatrixXd R = Eigen::MatrixXd::Zero(5, 5);
    R.diagonal() << o.position_sigma_m * o.position_sigma_m,
        o.position_sigma_m * o.position_sigma_m, o.position_sigma_m * o.position_sigma_m,
        o.axis_sigma_rad * o.axis_sigma_rad, o.axis_sigma_rad * o.axis_sigma_rad;
    const Eigen::MatrixXd S = H * P * H.transpose() + R;
    const Eigen::MatrixXd Si = S.inverse();
    const double nis = nu.dot(Si * nu);
    const Eigen::MatrixXd K = P * H.transpose() * Si;
    q += K * nu;
    P = (Eigen::MatrixXd::Identity(6, 6) - K * H) * P;
    benchmark::DoNotOptimize(nis);
    benchmark::DoNotOptimize(q.data());
    benchmark::DoNotOptimize(P.data());
  }
}
BENCHMARK(BM_Update5DofNaiveDynamic);

}  // namespace

BENCHMARK_MAIN();
