// HDF5 export/import of OCP QPs (online/qp/qp_hdf5.h): exact round trip including +-inf bounds and the
// solution, replay of a loaded QP, shape checks, and the files cms_qp_bench --dump writes.
#include "online/qp/qp_hdf5.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "io/errors.h"
#include "online/qp/riccati_ipm_solver.h"
#include "online/qp/standard_problems.h"
#include "tests/qp/test_problems.h"
#include "tests/qp/test_solvers.h"

namespace cms::qp {
namespace {

std::string TempPath(const std::string& name) {
  const char* dir = std::getenv("TEST_TMPDIR");
  return std::string(dir != nullptr ? dir : "/tmp") + "/cms_qp_hdf5_test_" + name + ".h5";
}

template <int NX, int NU>
void ExpectSameQp(const OcpQp<NX, NU>& a, const OcpQp<NX, NU>& b) {
  ASSERT_EQ(a.N, b.N);
  for (int k = 0; k <= a.N; ++k) {
    EXPECT_EQ(a.Q[k], b.Q[k]) << k;
    EXPECT_EQ(a.q[k], b.q[k]) << k;
    EXPECT_EQ(a.x_lower[k], b.x_lower[k]) << k;  // Bitwise, including +-inf.
    EXPECT_EQ(a.x_upper[k], b.x_upper[k]) << k;
    if (k == a.N) break;
    EXPECT_EQ(a.S[k], b.S[k]) << k;
    EXPECT_EQ(a.R[k], b.R[k]) << k;
    EXPECT_EQ(a.A[k], b.A[k]) << k;
    EXPECT_EQ(a.B[k], b.B[k]) << k;
    EXPECT_EQ(a.r[k], b.r[k]) << k;
    EXPECT_EQ(a.b[k], b.b[k]) << k;
    EXPECT_EQ(a.u_lower[k], b.u_lower[k]) << k;
    EXPECT_EQ(a.u_upper[k], b.u_upper[k]) << k;
  }
}

TEST(QpHdf5, RoundTripWithInfiniteBoundsAndSolution) {
  std::mt19937 rng(42);
  testing::RandomQpConfig config;
  config.horizon = 12;
  config.infinite_bound_probability = 0.4;
  const OcpQp<6, 3> qp = testing::RandomGaussNewtonQp<6, 3>(config, &rng);
  RiccatiIpmSolver<6, 3> solver(qp.N);
  OcpQpSolution<6, 3> solution(qp.N);
  ASSERT_EQ(solver.Solve(qp, &solution), SolverStatus::kSolved);

  const std::string path = TempPath("roundtrip");
  const OcpQpSolutionData solution_data = ToData(solution, ToString(solver.summary().status));
  SaveOcpQp(path, ToData(qp), &solution_data);
  OcpQpSolutionData loaded_solution;
  const OcpQp<6, 3> loaded = FromData<6, 3>(LoadOcpQpData(path, "/", &loaded_solution));
  ExpectSameQp(qp, loaded);
  EXPECT_EQ(loaded_solution.status, "solved");
  OcpQpSolution<6, 3> s;
  FromData(loaded_solution, &s);
  for (int k = 0; k <= qp.N; ++k) {
    EXPECT_EQ(s.x[k], solution.x[k]);
    EXPECT_EQ(s.lam_x_upper[k], solution.lam_x_upper[k]);
  }
  for (int k = 0; k < qp.N; ++k) EXPECT_EQ(s.pi[k], solution.pi[k]);

  // Replay: the loaded QP solves to the same solution (same data, deterministic solver).
  OcpQpSolution<6, 3> replay(qp.N);
  ASSERT_EQ(solver.Solve(loaded, &replay), SolverStatus::kSolved);
  for (int k = 0; k <= qp.N; ++k) EXPECT_EQ(replay.x[k], solution.x[k]);
  std::remove(path.c_str());
}

TEST(QpHdf5, SeveralGroupsAndSizeMismatch) {
  const std::string path = TempPath("groups");
  const OcpQp<16, 8> a = MakeStandardProblem<16>();
  const OcpQp<22, 8> b = MakeStandardProblem<22>();
  SaveOcpQps(path, {{"N60_nx16", ToData(a)}, {"N60_nx22", ToData(b)}});
  ExpectSameQp(a, FromData<16, 8>(LoadOcpQpData(path, "N60_nx16")));
  const OcpQpData d = LoadOcpQpData(path, "N60_nx22");
  EXPECT_EQ(d.nx, 22);
  EXPECT_EQ(d.nu, 8);
  ExpectSameQp(b, FromData<22, 8>(d));
  EXPECT_THROW((FromData<16, 8>(d)), std::invalid_argument);
  EXPECT_THROW(LoadOcpQpData(path, "no_such_group"), InputError);
  EXPECT_THROW(LoadOcpQpData(TempPath("missing_file"), "/"), InputError);
  std::remove(path.c_str());
}

TEST(QpHdf5, InconsistentDataIsRejected) {
  OcpQpData d = ToData(MakeStandardProblem<16>(StandardProblemConfig{10}));
  d.Q.pop_back();
  EXPECT_THROW(SaveOcpQp(TempPath("bad"), d), InputError);
}

TEST(QpHdf5, BenchDumpWritesTheStandardProblems) {
  const char* bin = std::getenv("CMS_BIN_DIR");
  if (bin == nullptr) GTEST_SKIP() << "CMS_BIN_DIR not set (run through ctest)";
  const std::string path = TempPath("bench_dump");
  const std::string command = std::string(bin) + "/cms_qp_bench --repetitions=1 --long_repetitions=1 --dump=" +
                              path + " > /dev/null";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  OcpQpSolutionData solution;
  const OcpQp<22, 8> qp = FromData<22, 8>(LoadOcpQpData(path, "N60_nx22", &solution));
  ExpectSameQp(MakeStandardProblem<22>(), qp);
  EXPECT_EQ(solution.status, "solved");
  EXPECT_EQ(LoadOcpQpData(path, "N1000_nx16").N, 1000);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace cms::qp
